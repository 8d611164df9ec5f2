"""The bad inputs a fault-injection audit found getting through, each refused with exit code 2 and
one line naming the file, the field and what is allowed, writing nothing; and the messages that named
the wrong thing, naming the right one."""

import pytest

from wheeliekit.cli import main

UNCERTAINTY = {
    "unknown key": '[uncertainty]\n"user.masss" = 2\n',
    "negative sigma": '[uncertainty]\n"user.mass" = -2\n',
    "not positive definite": ('[uncertainty]\n"user.mass" = 2\n"user.stature" = 0.02\n"user.offset" = 0.01\n'
                              '[correlation]\n"user.mass, user.stature" = 0.9\n"user.mass, user.offset" = 0.9\n'
                              '"user.stature, user.offset" = -0.9\n'),
    "correlation alone": '[correlation]\n"user.mass, user.stature" = 0.5\n',
}
UNCERTAINTY_MESSAGES = {"unknown key": "[uncertainty] user.masss is not a parameter",
                        "negative sigma": "user.mass = -2 is not allowed",
                        "not positive definite": "not a valid correlation matrix",
                        "correlation alone": "[correlation] without [uncertainty]"}
READERS = {  # every command that reads a params file, as the audit found them silent
    "liftoff --curb-height": ["liftoff", "--curb-height", "0.05", "--curb-distance", "0.3"],
    "liftoff --model trunk": ["liftoff", "--model", "trunk"],
    "simulate wheelie": ["simulate", "wheelie"],
    "tune": ["tune"],
    "identify": ["identify", "--log", "{log}", "--estimate", "user.offset"],
}


def _measure_file(tmp_path, capsys, replace: tuple[str, str] | None = None, name="m.toml"):
    assert main(["measure", "--template"]) == 0
    text = capsys.readouterr().out
    if replace is not None:
        assert replace[0] in text
        text = text.replace(*replace, 1)
    path = tmp_path / name
    path.write_text(text)
    return path


def _refused(tmp_path, capsys, args, fragment):
    """exit 2, one line containing ``fragment``, and nothing new in ``tmp_path``."""
    before = sorted(p.name for p in tmp_path.iterdir())
    out = tmp_path / "never"
    code = main([str(a) for a in args] + (["--out", str(out)] if args[0] not in ("tune", "design") else []))
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, (args, captured.err[-500:])
    assert len(lines) == 1 and lines[0].startswith("wheeliekit: error:"), (args, captured.err[-500:])
    assert fragment in lines[0], (args, lines[0])
    assert sorted(p.name for p in tmp_path.iterdir()) == before, args
    return lines[0]


@pytest.mark.parametrize("periods, fragment", [
    ("[nan, 1.8598, 1.8618]", "inertia[0].trials[0].periods[0] = nan is not allowed; expected a finite number in "
                              "(0.0, 600.0] s"),
    ("[1.8578, inf, 1.8618]", "inertia[0].trials[0].periods[1] = inf is not allowed"),
    ("[1e300, 1e300, 1e300]", "inertia[0].trials[0].periods[0] = 1e+300 is not allowed; expected a number in "
                              "(0.0, 600.0] s"),
])
def test_measure_refuses_periods_that_are_not_periods(tmp_path, capsys, periods, fragment):
    path = _measure_file(tmp_path, capsys, ("[1.8578, 1.8598, 1.8618]", periods))
    line = _refused(tmp_path, capsys, ["measure", path], fragment)
    assert "m.toml" in line


@pytest.mark.parametrize("replace, fragment", [
    (("with_wheels = [17.79, 17.77, 17.78]", "with_wheels = [17.79, nan, 17.78]"),
     "masses.with_wheels[1] = nan is not allowed; expected a finite number in (0.0, 1000.0] kg"),
    (("wheels = 2 ", "wheel_count = 2 "), "masses.wheel_count is not a parameter; masses has: with_wheels, "
                                          "without_wheels, resolution, wheels"),
    (("resolution = 0.01", "resolution = -1"), "masses.resolution = -1 is not allowed; expected a number in "
                                               "[0.0, 5.0] kg"),
    (("scale = 0.001 ", "scale = -0.001 "), "centre_of_mass.scale = -0.001 is not allowed; expected a number > 0.0"),
    (("with_wheels = [17.79, 17.77, 17.78]", ""), "masses.with_wheels is missing"),
])
def test_measure_names_the_field_written_and_its_range(tmp_path, capsys, replace, fragment):
    path = _measure_file(tmp_path, capsys, replace)
    line = _refused(tmp_path, capsys, ["measure", path], fragment)
    assert "m.toml" in line and "{" not in line  # the field, never its whole parent table


@pytest.mark.parametrize("case", list(UNCERTAINTY))
@pytest.mark.parametrize("reader", list(READERS))
def test_every_reader_of_a_params_file_checks_its_uncertainty_tables(tmp_path, capsys, case, reader):
    params = tmp_path / "p.toml"
    params.write_text('preset = "agile2009-nominal"\n[user]\nmass = 80\n' + UNCERTAINTY[case])
    log = tmp_path / "trial.csv"
    log.write_text("t,phi,tau\n0,0.1,0\n0.01,0.1,0\n")
    args = [a.replace("{log}", str(log)) for a in READERS[reader]]
    line = _refused(tmp_path, capsys, [*args, "--params", params], UNCERTAINTY_MESSAGES[case])
    assert "p.toml" in line


def test_params_files_that_say_two_things_or_nothing_are_refused(tmp_path, capsys):
    both = tmp_path / "both.toml"
    both.write_text("[user]\nmass = 80\nbmi = 25\n")
    _refused(tmp_path, capsys, ["liftoff", "--params", both], "both.toml: [user] gives both mass = 80 and bmi = 25")
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    _refused(tmp_path, capsys, ["liftoff", "--params", empty], "empty.toml: no parameters in the file")
    comments = tmp_path / "comments.toml"
    comments.write_text("# only a comment\n")
    _refused(tmp_path, capsys, ["liftoff", "--params", comments], "comments.toml: no parameters in the file")


def test_a_bmi_alone_in_a_params_file_sets_the_mass(tmp_path, capsys):
    """Not the preset's 75 kg: BMI 30 at 1.75 m is 91.875 kg."""
    import json

    bmi = tmp_path / "bmi.toml"
    bmi.write_text("[user]\nbmi = 30\n")
    assert main(["liftoff-torque", "--params", str(bmi), "--json"]) == 0
    assert "91.88 kg, 1.75 m" in json.loads(capsys.readouterr().out)["solved_for"]


def test_options_that_would_be_ignored_or_run_forever_are_refused(tmp_path, capsys):
    _refused(tmp_path, capsys, ["simulate", "wheelie", "--scenario", "ramp", "--slope", "0.05", "--ramp-at", "1e6"],
             "ramp_at = 1000000.0 is not allowed; expected a distance in [0, 50] m")
    _refused(tmp_path, capsys, ["simulate", "wheelie", "--speed", "0.8"], "--speed needs --scenario ramp")
    _refused(tmp_path, capsys, ["simulate", "wheelie", "--ramp-at", "3"], "--ramp-at needs --scenario ramp")
    _refused(tmp_path, capsys, ["fitting", "--trunk", "--hip-torques", "50:0:5"], "START must not exceed STOP")
    _refused(tmp_path, capsys, ["simulate", "balance", "--controller", "dsmc"], "--controller dsmc is a discrete law")
    _refused(tmp_path, capsys, ["design", "--controller", "dsmc"], "--controller dsmc is a discrete law")


@pytest.mark.parametrize("rows, fragment", [
    ("name,stature,mass\nann,1.70,70\nann,1.80,80\n", "line 3: the name 'ann' is already on line 2"),
    ("stature,mass,mass\n1.70,70,71\n", "the column mass appears twice in the header"),
    ("stature,mass\n1.70,70,5\n", "line 2: 3 cells, the header has 2"),
    ("stature,mass\n1.70\n", "line 2: 1 cells, the header has 2"),
    ("stature,mass\n" + "1.70,70\n" * 10_000, "10000 users; a fitting table takes at most 200"),
])
def test_a_users_file_is_checked_before_a_long_run(tmp_path, capsys, rows, fragment):
    users = tmp_path / "users.csv"
    users.write_text(rows)
    line = _refused(tmp_path, capsys, ["fitting", "--users", users, "--json"], fragment)
    assert "users.csv" in line


def test_identify_names_what_is_wrong_with_the_log_and_its_window(tmp_path, capsys):
    log = tmp_path / "trial.csv"
    log.write_text("t,phi,tau\n0,0.1,0\n0.01,0.1,0\n0.02,0.1,0\n")
    base = ["identify", "--log", log, "--estimate", "user.offset"]
    _refused(tmp_path, capsys, [*base, "--start", "3", "--stop", "1"], "--start 3 s is not before --stop 1 s")
    _refused(tmp_path, capsys, [*base, "--start", "3"], "0 sample(s) between --start and --stop; the log covers 0 to 0.02 s")
    _refused(tmp_path, capsys, [*base, "--seed", "-1"], "--seed = -1 is not allowed")
    header = tmp_path / "header.csv"
    header.write_text("t,phi,tau\n")
    _refused(tmp_path, capsys, ["identify", "--log", header, "--estimate", "user.offset"],
             "header.csv: a header and no samples")
    wide = tmp_path / "wide.csv"
    wide.write_text("t," + "x" * 4096 + "\n0,1\n")
    line = _refused(tmp_path, capsys, ["identify", "--log", wide, "--estimate", "user.offset"], "unknown column")
    assert len(line) < 400 and "4098 characters" in line
    big = tmp_path / "big.csv"
    with open(big, "wb") as f:
        f.truncate(52_000_000)  # a sparse 52 MB file: refused by its size, never read
    _refused(tmp_path, capsys, ["identify", "--log", big, "--estimate", "user.offset"],
             "big.csv: 52 MB; a trial log of at most 32 MB is read")
    many = tmp_path / "many.csv"
    many.write_text("t,phi,tau\n" + "".join(f"{k * 0.00001:.5f},0.1,0\n" for k in range(130_000)))
    _refused(tmp_path, capsys, ["identify", "--log", many, "--estimate", "user.offset"],
             "130000 samples between --start and --stop; identify handles at most 120000")


def test_identify_reads_a_log_with_a_byte_order_mark(tmp_path, capsys):
    """Spreadsheets write one; the header is then 't', not '\\ufefft'."""
    log = tmp_path / "bom.csv"
    log.write_bytes("\ufefft,phi\n0,0.1\n0.01,0.1\n".encode("utf-8"))
    code = main(["identify", "--log", str(log), "--estimate", "user.offset"])
    err = capsys.readouterr().err
    assert code == 2 and "no column tau or current" in err and "\ufeff" not in err  # read, then judged


def test_a_studys_unknown_key_is_answered_with_its_own_tables_keys(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text('[study]\nname = "x"\nplant = "wheelie"\ntask = "curb"\ncontrollers = ["paper"]\n'
                     '[report]\ncolour = "red"\n[[axes]]\nname = "torque_max"\nvalues = [60.0]\n')
    _refused(tmp_path, capsys, ["sweep", "run", study], "unknown key 'report.colour' (= 'red'); [report] has: map")
