"""A command loads only what it uses: `liftoff --json` prints its answer without the page machinery
(Plotly, Jinja2), the sweep engine (Dask), SciPy's integrators or the self-balancing chair, and,
without --out, writes nothing."""

import json
import subprocess
import sys

PROBE = """
import json, sys
from wheeliekit.cli import main
code = main(sys.argv[1:])
loaded = sorted(m for m in sys.modules if m.split(".")[0] in ("plotly", "dask", "distributed", "jinja2", "scipy")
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
