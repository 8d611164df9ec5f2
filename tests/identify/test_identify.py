"""Identification from recorded trials, checked on synthetic trials made by the exact simulator from
known parameters with the firmware model's sensor noise and quantisation: the 95 % intervals cover
the truth, a parameter the trial cannot see is flagged, and a bad log exits 2 with one line."""

import json

import numpy as np
import pytest

from wheeliekit.cli import main
from wheeliekit.identify.log import read_log
from wheeliekit.identify.models import balance_model, wheelie_model
from wheeliekit.identify.shooting import IdentifyOptions, identify
from wheeliekit.identify.synthetic import balance_trial, wheelie_trial
from wheeliekit.params.balance import prototype_preset

NAMES = ["chair.frame_inertia", "user.offset", "chair.rolling_resistance"]
TRUTH = {"chair.frame_inertia": 1.67, "user.offset": 0.0, "chair.rolling_resistance": 0.01}
START = {"chair.frame_inertia": 2.0, "user.offset": 0.01, "chair.rolling_resistance": 0.005}


@pytest.fixture(scope="module")
def truth(nominal):
    return nominal.replace(**TRUTH)


def _log(frame, tmp_path, model, name="trial.csv"):
    path = tmp_path / name
    frame.to_csv(path, index=False)
    return read_log(path, model.channels, model.inputs, model.alternatives)


def test_the_95_percent_intervals_cover_the_truth_over_50_noise_seeds(truth, nominal, tmp_path):
    model, start = wheelie_model(), nominal.replace(**START)
    true = np.array([TRUTH[n] for n in NAMES])
    inside = []
    for seed in range(50):
        result = identify(model, start, _log(wheelie_trial(truth, duration=4.0, seed=seed), tmp_path, model), NAMES)
        assert result.success and not result.warnings
        inside.append((result.low <= true) & (true <= result.high))
    coverage = np.mean(inside)
    print(f"coverage of the 95 % intervals: {coverage:.3f} over 50 seeds × 3 parameters "
          f"({np.mean(inside, axis=0).round(2).tolist()} per parameter)")
    assert coverage >= 0.90


def test_a_parameter_the_trial_cannot_see_is_flagged(truth, nominal, tmp_path):
    model = wheelie_model()
    log = _log(wheelie_trial(truth, duration=4.0, seed=1), tmp_path, model)
    # the casters' inertia acts only with four wheels down; Jc scale and frame inertia are one product
    result = identify(model, nominal, log, ["chair.caster_inertia", "chair.frame_inertia", "reading.jc_scale"])
    text = " ".join(result.warnings)
    assert "chair.caster_inertia is not identifiable" in text
    assert "chair.frame_inertia and reading.jc_scale cannot be told apart" in text


def test_the_bootstrap_agrees_with_the_gauss_newton_errors(truth, nominal, tmp_path):
    model = wheelie_model()
    log = _log(wheelie_trial(truth, duration=4.0, seed=2), tmp_path, model)
    start = truth.replace(**{n: START[n] for n in NAMES[:2]})  # the rolling resistance held at the truth
    result = identify(model, start, log, NAMES[:2], IdentifyOptions(bootstrap=40, seed=0))
    # 40 repeats estimate a standard error to about ±11 % (one sd)
    assert result.bootstrap_se == pytest.approx(result.se, rel=0.35)


def test_the_balancing_chair_from_a_step_response(tmp_path):
    truth = prototype_preset().model_copy(update={"m4": 95.0, "l4": 0.40})
    model = balance_model()
    log = _log(balance_trial(truth, seed=0), tmp_path, model)
    result = identify(model, prototype_preset(), log, ["m4", "l4"])
    assert result.success and not result.warnings
    for i, value in enumerate((95.0, 0.40)):
        assert abs(result.values[i] - value) <= 3 * result.se[i]


@pytest.mark.slow  # 15 fits of the balancing chair, 110 s; the wheelie's subsets run in the suite
def test_every_channel_subset_of_the_balancing_chair(tmp_path):
    """The how-to allows any subset of the balancing chair's channels too: each of the 15 identifies m4
    and l4 within 3 standard errors of the truth (95 kg, 0.40 m), or says in a warning that it does not,
    or is refused in one ConfigError — never an exception of another kind."""
    import itertools

    from wheeliekit.errors import ConfigError

    truth = prototype_preset().model_copy(update={"m4": 95.0, "l4": 0.40})
    model = balance_model()
    trial = balance_trial(truth, seed=0)
    outcomes = {}
    for k in range(1, 5):
        for subset in itertools.combinations(model.states, k):
            log = _log(trial[["t", *subset, "V1", "V2"]], tmp_path, model, name=f"{'_'.join(subset)}.csv")
            try:
                result = identify(model, prototype_preset(), log, ["m4", "l4"])
            except ConfigError as exc:
                assert "\n" not in str(exc)
                outcomes[subset] = "refused"
                continue
            near = all(abs(result.values[i] - v) <= 3 * result.se[i] for i, v in enumerate((95.0, 0.40)))
            outcomes[subset] = "near" if near else "flagged" if result.warnings else \
                f"off {result.values.round(3).tolist()} ± {result.se.round(3).tolist()}"
    print(outcomes)
    # v and θ3 without the gyro: m4 110 ± 4.6 kg, 3.3 standard errors off, and the θ3 residuals'
    # Ljung–Box p = 6e-12 says the intervals are too narrow
    assert all(v in ("near", "flagged", "refused") for v in outcomes.values()), outcomes
    assert list(outcomes.values()).count("near") >= 12


def test_the_command_writes_a_params_file_with_the_estimates(truth, tmp_path, capsys):
    wheelie_trial(truth, duration=4.0, seed=3).to_csv(tmp_path / "trial.csv", index=False)
    (tmp_path / "chair.toml").write_text("[chair]\nrolling_resistance = 0.01\nframe_inertia = 2.0\n")
    out = tmp_path / "out"
    assert main(["identify", "--log", str(tmp_path / "trial.csv"), "--estimate", "chair.frame_inertia",
                 "--params", str(tmp_path / "chair.toml"), "--out", str(out), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    estimate = payload["estimates"]["chair.frame_inertia"]
    assert estimate["ci95"][0] < 1.67 < estimate["ci95"][1]
    text = (out / "identified.toml").read_text()
    assert "frame_inertia =" in text and '"chair.frame_inertia" =' in text
    assert (out / "identify.html").exists() and (out / "fit.columns.csv").exists()
    # the file is the whole parameter set: the starting file's chair, the estimate over it, the user
    from wheeliekit.params import load_params
    identified = load_params(out / "identified.toml")
    assert identified.chair.rolling_resistance == 0.01
    assert identified.chair.frame_inertia == pytest.approx(estimate["value"], rel=1e-12)
    assert main(["liftoff-torque", "--params", str(out / "identified.toml"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["solved_for"].startswith("identified.toml: 75 kg, 1.75 m")


def test_identified_toml_keeps_the_user_it_was_identified_for(truth, tmp_path, capsys):
    """The file carries the user and chair it was identified for, not only the estimates."""
    from wheeliekit.params import load_params

    wheelie_trial(truth, duration=2.0, seed=4).to_csv(tmp_path / "trial.csv", index=False)
    (tmp_path / "user.toml").write_text("[user]\nmass = 82\nstature = 1.8\n[chair]\nframe_mass = 11.5\n")
    assert main(["identify", "--log", str(tmp_path / "trial.csv"), "--estimate", "reading.jc_scale",
                 "--params", str(tmp_path / "user.toml"), "--out", str(tmp_path / "o"), "--json"]) == 0
    capsys.readouterr()
    identified = load_params(tmp_path / "o" / "identified.toml")
    assert (identified.user.mass, identified.user.stature, identified.chair.frame_mass) == (82.0, 1.8, 11.5)


GOOD = "t,phi,tau\n0,0.28,90\n0.01,0.279,90\n0.02,0.277,90\n"  # well formed, but 3 values


@pytest.mark.parametrize("text, message", [
    ("phi,tau\n0.1,2\n", "no column t"),
    ("t,phi,tau\n0,0.1,1\n0.02,0.1,1\n0.01,0.1,1\n", "t is not increasing at row 4"),
    ("t,phi,tau\n0,0.1,1\n0.01,nan,1\n", "row 3, column phi: nan (a sensor fault?)"),
    ("t,phi,tau\n0,16.0,1\n0.01,16.2,1\n", "column phi reaches 16.2, beyond 1.5708 rad; phi is in rad"),
    ("t,phi,tau\n0,0.1,1\n10,0.1,1\n20,0.1,1\n", "is it in milliseconds"),
    ("t,phi,tau\n0,0.1,1\n0.01,0.1,\n", "tau is empty"),
    ("t,phi\n0,0.1\n0.01,0.1\n", "no column tau or current"),
    ("t,phi,tau,speed\n0,0.1,1,2\n", "unknown column 'speed'"),
    (GOOD, "cannot fit 3 parameters"),
])
def test_bad_logs_exit_2_with_one_line_and_write_nothing(tmp_path, capsys, text, message):
    path = tmp_path / "trial.csv"
    path.write_text(text)
    out = tmp_path / "out"
    code = main(["identify", "--log", str(path), "--estimate", ",".join(NAMES), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and message in err, err
    assert not out.exists()


def test_an_unknown_name_to_estimate_exits_2(tmp_path, capsys):
    path = tmp_path / "trial.csv"
    path.write_text(GOOD)
    assert main(["identify", "--log", str(path), "--estimate", "chair.frame_inertai"]) == 2
    assert "chair.frame_inertai is not a parameter; known here:" in capsys.readouterr().err


def _subset_outcome(log, params, capsys, *extra) -> str:
    """`identify` of the first two NAMES from ``log`` started at ``params``: "refused" (exit 2, one
    line), "covered" (both intervals hold the truth) or "missed"; never a traceback."""
    from wheeliekit.cli import main

    code = main(["identify", "--log", str(log), "--estimate", ",".join(NAMES[:2]), "--params", str(params),
                 *extra, "--json"])
    out, err = capsys.readouterr()
    assert "Traceback" not in err and code in (0, 2), (log.name, err[-300:])
    if code == 2:
        assert err.strip().count("\n") == 0, (log.name, err)
        return "refused"
    estimates = json.loads(out)["estimates"]
    return "covered" if all(e["ci95"][0] <= TRUTH[n] <= e["ci95"][1] for n, e in estimates.items()) else "missed"


def test_every_channel_subset_identifies_or_is_refused_in_one_line(truth, nominal, tmp_path, capsys):
    """The how-to allows any subset of the wheelie's channels (with the torque): each one either gives
    estimates whose 95 % intervals hold the truth, or exits 2 with one line — never a traceback (a log
    with dtheta and no theta, whose wheel angle no channel fixes, included)."""
    import itertools

    trial = wheelie_trial(truth, duration=4.0, seed=5)
    trial["dtheta"] = trial["theta"].diff().fillna(0.0) / trial["t"].diff().fillna(1.0)
    params = tmp_path / "start.toml"
    params.write_text(f'preset = "agile2009-nominal"\n[chair]\nframe_inertia = {START[NAMES[0]]}\n'
                      f'rolling_resistance = {TRUTH[NAMES[2]]}\n[user]\noffset = {START[NAMES[1]]}\n')
    outcomes = {}
    for k in range(1, 5):
        for subset in itertools.combinations(("phi", "dphi", "theta", "dtheta"), k):
            log = tmp_path / f"{'_'.join(subset)}.csv"
            trial[["t", *subset, "tau"]].to_csv(log, index=False)
            outcomes[subset] = _subset_outcome(log, params, capsys)
    print(outcomes)
    assert list(outcomes.values()).count("missed") <= 1, outcomes  # 15 subsets × 2 intervals at 95 %


def test_every_subset_with_the_imu_pitch_or_the_encoder_counts(truth, nominal, tmp_path, capsys):
    """The same trial with the IMU's pitch for phi and the encoder's counts (400 a turn) for theta: the
    12 subsets with either, each identified within its intervals or refused in one line. The pitch
    without a wheel channel is refused: with the wheel's motion unseen, the rolling resistance holds
    the frame at a rest angle the offset then follows (it came out 0.0077 ± 0.00015 m, truth 0)."""
    import math

    from wheeliekit.models import compose

    trial = wheelie_trial(truth, duration=4.0, seed=5)
    trial["dtheta"] = trial["theta"].diff().fillna(0.0) / trial["t"].diff().fillna(1.0)
    trial["pitch"] = trial["phi"] - compose(truth).phi0
    trial["counts"] = np.round(trial["theta"] / (2 * math.pi / 400))
    params = tmp_path / "start.toml"
    params.write_text(f'preset = "agile2009-nominal"\n[chair]\nframe_inertia = {START[NAMES[0]]}\n'
                      f'rolling_resistance = {TRUTH[NAMES[2]]}\n[user]\noffset = {START[NAMES[1]]}\n')
    outcomes = {}
    for angle, wheel in ((("pitch",), ()), ((), ("counts",)), (("pitch",), ("counts",))):
        for rates in ((), ("dphi",), ("dtheta",), ("dphi", "dtheta")):
            subset = (*angle, *rates, *wheel)
            log = tmp_path / f"{'_'.join(subset)}.csv"
            trial[["t", *subset, "tau"]].to_csv(log, index=False)
            outcomes[subset] = _subset_outcome(log, params, capsys, "--counts-per-rev", "400")
    print(outcomes)
    assert len(outcomes) == 12 and list(outcomes.values()).count("missed") <= 1, outcomes
    assert outcomes[("pitch",)] == outcomes[("pitch", "dphi")] == "refused"


def test_a_parameter_at_its_physical_bound_gets_a_one_sided_interval(nominal, tmp_path, capsys):
    """A chair with no rolling resistance: the estimate sits at the bound 0 (9.9e-10 ± 1.2e-5); its
    interval is cut there, the output says so, and the params file it writes is accepted."""
    from wheeliekit.cli import main
    from wheeliekit.params import load_params

    free = nominal.replace(**{"chair.rolling_resistance": 0.0})
    wheelie_trial(free, duration=4.0, seed=3).to_csv(tmp_path / "trial.csv", index=False)
    assert main(["identify", "--log", str(tmp_path / "trial.csv"), "--estimate",
                 "chair.rolling_resistance,reading.jc_scale", "--out", str(tmp_path / "o"), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    rolling = payload["estimates"]["chair.rolling_resistance"]
    assert rolling["at_bound"] and rolling["ci95"][0] == 0.0 and rolling["value"] >= 0.0
    assert "at_bound" not in payload["estimates"]["reading.jc_scale"]
    assert any("reaches the lower bound 0" in w for w in payload["warnings"])
    assert load_params(tmp_path / "o" / "identified.toml").chair.rolling_resistance >= 0.0
