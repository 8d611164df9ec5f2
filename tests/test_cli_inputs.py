"""The command line as a new user meets it: help that keeps its units and lists every accepted
value, user text that is never terminal markup, and every bad input refused with exit code 2, one
line on stderr and nothing written."""

import json
import re

import pytest
import typer

from wheeliekit.cli import app, main

STUDY = """
[study]
name = {name}
plant = "balance"
modes = ["joystick"]
metrics = ["stable"]
[[axes]]
name = "m4"
values = [80.0]
"""


def run(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("args", [[], ["sweep"], ["simulate"], ["robust"], ["--help"], ["liftoff", "--help"]])
def test_groups_alone_print_their_help_and_exit_0(capsys, args):
    code, out, err = run(capsys, *args)
    assert code == 0 and "Usage: wheeliekit" in out and "Traceback" not in err


def test_version(capsys):
    from importlib.metadata import version
    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.strip() == f"wheeliekit {version('wheeliekit')}"


def test_help_keeps_its_units(capsys):
    _, out, _ = run(capsys, "liftoff", "--help")
    for unit in ("[kg]", "[m]", "[s]", "[N·m]"):
        assert unit in out
    _, out, _ = run(capsys, "simulate", "wheelie", "--help")
    assert "[rad]" in out


def _help_of(*path):
    command = typer.main.get_command(app)
    for name in path:
        command = command.commands[name]
    return {p.name: (p.help or "") for p in command.params}


def _listed(text):
    return set(re.findall(r"[a-z][a-z0-9-]*", text))


def test_every_help_lists_every_accepted_value():
    from wheeliekit.control.balance_designs import CONTROLLERS, PLANTS
    from wheeliekit.control.modes import MODES
    from wheeliekit.ocp.transcription import TRANSCRIPTIONS
    from wheeliekit.robustness.wheelie_families import FAMILIES, GAINS
    from wheeliekit.sim.balance_scenarios import SCENARIO_NAMES

    balance = _help_of("simulate", "balance")
    assert set(CONTROLLERS) <= _listed(balance["controller"])
    assert set(MODES) <= _listed(balance["mode"])
    assert set(SCENARIO_NAMES) <= set(re.findall(r"[A-Za-z0-9-]+", balance["scenario"]))
    assert set(PLANTS) <= _listed(balance["design_plant"])
    design = _help_of("design")
    assert set(CONTROLLERS) <= _listed(design["controller"]) and set(PLANTS) <= _listed(design["plant"])
    assert set(TRANSCRIPTIONS) <= _listed(_help_of("liftoff")["method"])
    wheelie = _help_of("simulate", "wheelie")
    assert set(GAINS) <= _listed(wheelie["gains"]) and set(FAMILIES) <= _listed(wheelie["family"])
    certify = _help_of("robust", "certify")
    assert set(CONTROLLERS) | set(GAINS) <= _listed(certify["controller"])


@pytest.mark.parametrize("name", ['"a[/]b"', '"[bold red]x[/]"', '"esc\\u001b[31mred"'])
def test_study_names_are_never_markup_or_escape_codes(tmp_path, capsys, name):
    spec = tmp_path / "s.toml"
    spec.write_text(STUDY.format(name=name))
    code, out, err = run(capsys, "sweep", "run", spec, "--out", tmp_path / "o", "--workers", 1)
    assert code == 0, err
    assert "\x1b" not in out + err
    code, out, _ = run(capsys, "sweep", "status", tmp_path / "o")
    assert code == 0 and "\x1b" not in out


def test_studies_lists_the_shipped_studies(capsys):
    code, out, _ = run(capsys, "studies", "--json")
    rows = {r["name"]: r for r in json.loads(out)["studies"]}
    assert code == 0 and rows["table64"]["points"] == 120 and rows["quick"]["description"]
    code, out, _ = run(capsys, "studies", "--show", "quick")
    assert code == 0 and 'name = "quick"' in out
    code, _, err = run(capsys, "studies", "--show", "nope")
    assert code == 2 and "unknown study 'nope'" in err


def _bad_inputs(tmp):
    """(arguments, a fragment of the one-line message) for each class of bad input."""
    (tmp / "latin1.toml").write_bytes('[study]\nname = "caf\xe9"\n'.encode("latin-1"))
    (tmp / "afile").write_text("x")
    specs = {
        "empty": 'conditions = []\n',
        "big": '[[axes]]\nname = "l4"\ngrid = { start = 0.3, stop = 0.4, num = 100000 }\n'
               '[[axes]]\nname = "l3"\ngrid = { start = 0.1, stop = 0.3, num = 100000 }\n',
        "both": '[sampling]\nmethod = "sobol"\nn = 4\nranges = { m4 = [60.0, 90.0] }\n',
        "nan": 'sensor_noise = inf\n',
        "map": '[report]\nmap = "J_rise"\n',
    }
    for key, extra in specs.items():
        text = STUDY.format(name='"x"')
        if key in ("empty", "nan"):
            text = text.replace('metrics = ["stable"]', 'metrics = ["stable"]\n' + extra)
        else:
            text += extra
        (tmp / f"{key}.toml").write_text(text)
    out = tmp / "never"
    return [
        (["sweep", "run", tmp / "latin1.toml", "--out", out], "not UTF-8"),
        (["liftoff", "--params", tmp / "latin1.toml", "--out", out], "not UTF-8"),
        (["sweep", "run", tmp / "empty.toml", "--out", out], "conditions"),
        (["sweep", "run", tmp / "big.toml", "--out", out], "10,000,000,000 points, more than the limit of 10,000,000"),
        (["sweep", "run", tmp / "both.toml", "--out", out], "'m4' is given both in [[axes]] and in [sampling]"),
        (["sweep", "run", tmp / "nan.toml", "--out", out], "sensor_noise = inf"),
        (["sweep", "run", tmp / "map.toml", "--out", out], "report.map: 'J_rise' is not a metric this study records"),
        (["sweep", "run", "quick", "--out", out, "--scheduler", "tcp:/127.0.0.1"], "--scheduler"),
        (["sweep", "run", "quick", "--out", out, "--scheduler", "tcp://127.0.0.1:99999"], "port 1–65535"),
        (["sweep", "run", "no-such-study", "--out", out], "unknown study 'no-such-study'"),
        (["sweep", "run", "quick", "--out", tmp / "afile" / "sub"], "is a file, not a folder"),
        (["sweep", "run", "quick", "--out", "/proc/wheeliekit-test/o"], "cannot write"),
        (["liftoff", "--out", tmp / "afile" / "sub"], "is a file, not a folder"),
        (["liftoff", "--out", "/proc/wheeliekit-test/o"], "cannot write"),
        (["reproduce", "--out", "/proc/wheeliekit-test/o"], "cannot write"),
        (["simulate", "balance", "--out", tmp / "afile" / "sub"], "is a file, not a folder"),
        (["robust", "certify", "--out", tmp / "afile" / "sub"], "is a file, not a folder"),
        (["fitting", "--torque-max", "nan", "--out", out], "--torque-max = nan"),
        (["fitting", "--margin", "nan", "--out", out], "--margin = nan"),
        (["fitting", "--offsets", "0:0.1:0", "--out", out], "NUM = '0'"),
        (["fitting", "--offsets", "0:nan:3", "--out", out], "finite"),
        (["simulate", "wheelie", "--torque-max", "nan", "--out", out], "--torque-max = nan"),
        (["simulate", "wheelie", "--fall-angle", "inf", "--out", out], "--fall-angle = inf"),
        (["simulate", "balance", "--discrete", "nan", "--out", out], "--discrete = nan"),
        (["liftoff", "--mass", "nan", "--out", out], "--mass = nan"),
        (["liftoff", "--tf-max", "-inf", "--out", out], "--tf-max = -inf"),
        (["liftoff-torque", "--map-bmi", "inf", "--out", out], "--map-bmi = inf"),
        (["tune", "--horizon", "nan"], "--horizon = nan"),
        (["robust", "certify", "--box", "m4=nan:100"], "finite"),
        (["robust", "certify", "--plant", "wheelie", "--torque-max", "inf"], "--torque-max = inf"),
        (["design", "--discrete", "inf"], "--discrete = inf"),
        (["liftoff", "--mass", "82,5", "--out", out], "--mass: '82,5' is not a number"),
        (["liftoff", "--stature", "", "--out", out], "--stature: '' is not a number"),
        (["tune", "--nodes", "4x"], "--nodes: '4x' is not a whole number"),
        (["robust", "certify", "--points", "1.5", "--out", out], "--points: '1.5' is not a whole number"),
        (["sweep", "run", "quick", "--out", out, "--workers", "two"], "--workers: 'two' is not a whole number"),
        (["liftoff", "--friction", "3", "--out", out], "friction = 3.0 is not allowed"),
        (["liftoff", "--friction", "0.5", "--users", "user.mass=60:90", "--out", out],
         "--friction goes with one lift-off or a curb"),
        (["liftoff", "--replay", "--model", "trunk", "--out", out], "--replay goes with the rigid lift-off or a curb"),
        (["liftoff", "--push-torque", "20", "--out", out], "--push-torque need"),
        (["tune", "--replay", "--users", "user.mass=60:90"], "--replay checks one user's tuned gains"),
        (["fitting", "--push-torque", "-1", "--out", out], "--push-torque = -1.0"),
        (["fitting", "--tipping-margin", "-1", "--out", out], "--tipping-margin = -1.0"),
        (["fitting", "--tipping-margin", "2", "--min-rear-stability", "10", "--out", out], "--tipping-margin sets"),
    ]


def test_every_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys):
    cases = _bad_inputs(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    for args, fragment in cases:
        code, out, err = run(capsys, *args)
        lines = err.strip().splitlines()
        assert code == 2, (args, err)
        assert len(lines) == 1 and lines[0].startswith("wheeliekit: error:"), (args, err)
        assert fragment in lines[0], (args, lines[0])
        assert sorted(p.name for p in tmp_path.iterdir()) == before, args


def _refused(capsys, out, *args):
    """Run a command that must be refused: exit code 2, the one line on stderr (returned), and its
    --out folder never created."""
    code, _, err = run(capsys, *args, "--out", out)
    lines = err.strip().splitlines()
    assert code == 2, (args, err)
    assert len(lines) == 1 and lines[0].startswith("wheeliekit: error:"), (args, err)
    assert not out.exists(), args
    return lines[0]


@pytest.mark.parametrize("command", ["tune", "liftoff"])
def test_users_refuses_an_unknown_parameter_and_lists_the_known_ones(tmp_path, capsys, command):
    line = _refused(capsys, tmp_path / "out", command, "--users", "nope.x=1:2")
    assert "--users" in line and "unknown parameter 'nope.x'" in line and "user.mass" in line


@pytest.mark.parametrize("command", ["tune", "liftoff"])
def test_users_with_an_unknown_user_field_creates_no_output_folder(tmp_path, capsys, command):
    line = _refused(capsys, tmp_path / "out", command, "--users", "user.foo=1:2")
    assert "unknown parameter 'user.foo'" in line


@pytest.mark.parametrize("command", ["tune", "liftoff"])
def test_users_refuses_the_same_parameter_twice(tmp_path, capsys, command):
    line = _refused(capsys, tmp_path / "out", command, "--users", "user.mass=60:90", "--users", "user.mass=70:80")
    assert "--users 'user.mass' is given twice" in line


@pytest.mark.parametrize("option", [["--firmware-law", "design"], ["--firmware-reading", "comma"], ["--wiring", "1"]])
def test_simulate_balance_refuses_firmware_options_without_firmware(tmp_path, capsys, option):
    line = _refused(capsys, tmp_path / "out", "simulate", "balance", *option)
    assert f"{option[0]} needs --firmware" in line


def test_a_refused_rerun_prints_its_one_line_and_no_progress_bar(tmp_path, capsys):
    spec, out = tmp_path / "s.toml", tmp_path / "o"
    spec.write_text(STUDY.format(name='"x"'))
    assert run(capsys, "sweep", "run", spec, "--out", out, "--workers", 1)[0] == 0
    code, _, err = run(capsys, "sweep", "run", spec, "--out", out, "--workers", 1)
    assert code == 2
    assert err.splitlines() == [f"wheeliekit: error: {out}: already holds this study; add --resume to run the "
                                "missing points"]


def test_reproduce_prints_one_line_per_stage_when_stderr_is_not_a_terminal(tmp_path, capsys, monkeypatch):
    import wheeliekit.reports.reproduce as reproduce

    def stages(out, progress=None, workers=None):
        for step in ("seed 000: minimum-effort lift-off", "seed 001: Table 6.1 (sweep)"):
            progress(step)
        return {"index": str(out / "index.html"), "reproduction_csv": str(out / "reproduction.csv"), "rows": 0}

    monkeypatch.setattr(reproduce, "reproduce", stages)
    code, _, err = run(capsys, "reproduce", "--out", tmp_path / "r")
    assert code == 0
    lines = err.splitlines()
    assert len(lines) == 2, err
    assert lines[0].startswith("wheeliekit: reproducing: seed 000: minimum-effort lift-off (")
    assert lines[1].startswith("wheeliekit: reproducing: seed 001: Table 6.1 (sweep) (")
