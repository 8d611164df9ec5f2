"""`wheeliekit trial` makes a synthetic log that `wheeliekit identify` reads back: the how-to followed
end to end from an installed program."""

import json

from wheeliekit.cli import main


def test_a_trial_made_by_the_command_is_identified_within_its_interval(tmp_path, capsys):
    log = tmp_path / "trial.csv"
    assert main(["trial", str(log), "--duration", "4", "--seed", "2", "--json"]) == 0
    made = json.loads(capsys.readouterr().out)
    assert made["rows"] == 401 and made["columns"] == ["t", "phi", "dphi", "theta", "tau"]
    start = tmp_path / "start.toml"
    start.write_text('preset = "agile2009-nominal"\n[reading]\njc_scale = 1.0\n')  # the truth is 1.2706
    assert main(["identify", "--log", str(log), "--estimate", "reading.jc_scale", "--params", str(start),
                 "--json"]) == 0
    estimate = json.loads(capsys.readouterr().out)["estimates"]["reading.jc_scale"]
    assert estimate["ci95"][0] <= 1.2706 <= estimate["ci95"][1]


def test_the_balancing_chairs_trial_and_bad_requests(tmp_path, capsys):
    assert main(["trial", str(tmp_path / "b.csv"), "--model", "balance", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["columns"] == ["t", "v", "omega", "dtheta3", "theta3", "V1", "V2"]
    for args, fragment in ((["x.txt"], "name it *.csv"), (["t.csv", "--duration", "0"], "--duration = 0.0"),
                           (["t.csv", "--rate", "1e6"], "--rate = 1000000.0"), (["t.csv", "--seed", "-1"], "--seed"),
                           (["t.csv", "--model", "bike"], "unknown model 'bike'"),
                           (["t.csv", "--model", "balance", "--mass", "80"], "come from --params")):
        before = sorted(p.name for p in tmp_path.iterdir())
        code = main(["trial", *[str(tmp_path / a) if a.endswith((".csv", ".txt")) else a for a in args]])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and fragment in err, (args, err)
        assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_the_coverage_check_on_the_nominal_trial(tmp_path, capsys):
    """`wheeliekit trial` as it comes (6 s at 100 Hz, 601 rows, quantised sensors), then `identify
    --coverage 50` of jc_scale and the offset: on 50 trials made from the estimate their 95 % intervals
    held the value 94 % and 96 % of the time (≥ 90 % asked), so neither is widened."""
    log = tmp_path / "trial.csv"
    assert main(["trial", str(log), "--json"]) == 0
    capsys.readouterr()
    assert main(["identify", "--log", str(log), "--estimate", "reading.jc_scale,user.offset", "--coverage", "50",
                 "--json"]) == 0
    estimates = json.loads(capsys.readouterr().out)["estimates"]
    for name, row in estimates.items():
        print(name, row["coverage"])
        assert row["coverage"]["trials"] == 50 and row["coverage"]["coverage"] >= 0.90
        assert row["coverage"]["widened_by"] == 1.0


def test_progress_off_a_terminal_and_on_one(tmp_path, capsys, monkeypatch):
    """Off a terminal (a pipe, a log): a line per stage once the run is past its quiet seconds; a short
    run prints none. On a terminal: the spinner's stage text, not lines."""
    from wheeliekit.cli import common

    log = tmp_path / "trial.csv"
    assert main(["trial", str(log), "--duration", "2", "--json"]) == 0
    capsys.readouterr()
    args = ["identify", "--log", str(log), "--estimate", "reading.jc_scale", "--coverage", "3", "--json"]
    assert main(args) == 0
    assert "wheeliekit: identify:" not in capsys.readouterr().err  # done within the quiet seconds
    from wheeliekit import progress_lines

    monkeypatch.setattr(progress_lines, "QUIET_S", 0.0)
    assert main(args) == 0
    lines = [x.rsplit(" (", 1)[0] for x in capsys.readouterr().err.splitlines() if x.startswith("wheeliekit: identify:")]
    assert lines[0] == "wheeliekit: identify: fitting reading.jc_scale to 201 samples (solve 1)"
    assert "wheeliekit: identify: the covariance" in lines
    assert "wheeliekit: identify: the coverage check's trials 0/3" in lines
    seen = []

    class Status:
        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def update(self, text):
            seen.append(text)

    monkeypatch.setattr(common.err_console, "status", lambda text, spinner: Status())
    monkeypatch.setattr(type(common.err_console), "is_terminal", property(lambda self: True))
    assert main(args) == 0
    assert "wheeliekit: identify:" not in capsys.readouterr().err
    assert "identify: the coverage check's trials 2/3" in seen
