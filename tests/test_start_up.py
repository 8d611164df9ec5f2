"""A command loads only what it uses: `liftoff --json` prints its answer without the page machinery
(Plotly, Jinja2), the sweep engine (Dask), SciPy's integrators, pandas or the self-balancing chair, and,
without --out, writes nothing."""

import json
import subprocess
import sys

from wheeliekit.cli.commands import COMMANDS

PROBE = """
import json, sys
from wheeliekit.cli import main
code = main(sys.argv[1:])
loaded = sorted(m for m in sys.modules if m.split(".")[0] in ("plotly", "dask", "distributed", "jinja2", "scipy",
                                                             "pandas", "pyarrow")
                or m in ("wheeliekit.models.balance", "wheeliekit.params.balance", "wheeliekit.sim.balance"))
sys.stderr.write(json.dumps({"code": code, "loaded": loaded}) + "\\n")
"""


def _run(tmp_path, *args):
    done = subprocess.run([sys.executable, "-c", PROBE, *args], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    return json.loads(done.stdout), json.loads(done.stderr.strip().splitlines()[-1])


def test_liftoff_json_imports_no_page_sweep_or_balance_module_and_writes_nothing(tmp_path):
    payload, probe = _run(tmp_path, "liftoff", "--json", "--nodes", "30")
    assert probe == {"code": 0, "loaded": []}
    assert payload["success"] and payload["outputs"] == {}
    assert list(tmp_path.iterdir()) == []


def test_liftoff_json_with_out_writes_the_files_it_lists(tmp_path):
    payload, probe = _run(tmp_path, "liftoff", "--json", "--nodes", "30", "--out", "here")
    assert probe["code"] == 0 and "plotly" in probe["loaded"]  # the page is drawn
    assert set(payload["outputs"]) == {"trajectory_csv", "html"}
    assert all((tmp_path / path).exists() for path in payload["outputs"].values())


def test_a_command_imports_only_its_own_command_module(tmp_path):
    """main imports the module of the command it runs (wheeliekit.cli.commands.COMMANDS) beside the
    shared ones; --help, which lists every command, imports them all."""
    probe = ("import json, sys\nfrom wheeliekit.cli import main\ncode = main(sys.argv[1:])\n"
             "sys.stderr.write(json.dumps(sorted(m for m in sys.modules if m.startswith('wheeliekit.cli.'))) + '\\n')")

    def cli_modules(*args):
        done = subprocess.run([sys.executable, "-c", probe, *args], cwd=tmp_path, capture_output=True, text=True,
                              timeout=300)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stderr.strip().splitlines()[-1])

    shared = ["wheeliekit.cli.commands", "wheeliekit.cli.common", "wheeliekit.cli.errors"]
    assert cli_modules("params", "--json") == shared + ["wheeliekit.cli.parameters"]
    assert cli_modules("sweep", "status", "--help") == shared + ["wheeliekit.cli.sweeps"]
    assert set(cli_modules("--help")) == set(shared) | {f"wheeliekit.cli.{m}" for m in COMMANDS.values()}


def test_the_command_table_names_every_command_and_the_module_that_defines_it():
    from wheeliekit.cli import app

    defined = {info.name or info.callback.__name__.replace("_", "-"): info.callback.__module__
               for info in app.registered_commands}
    defined |= {info.name: info.typer_instance.registered_commands[0].callback.__module__
                for info in app.registered_groups}
    assert defined == {name: f"wheeliekit.cli.{module}" for name, module in COMMANDS.items()}
