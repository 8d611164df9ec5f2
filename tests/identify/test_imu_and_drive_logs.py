"""Logs as a chair's own sensors give them: the IMU's frame pitch (φ = φ0 + pitch, φ0 moving with the
offset being estimated), the wheel encoder's counts, a motor current, and samples on four wheels before
the lift-off — trials made by the tests' own simulator of eqs 34/38 (independent_sim)."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from wheeliekit.cli import main
from wheeliekit.identify.log import read_log
from wheeliekit.identify.models import wheelie_model
from wheeliekit.identify.phases import liftoff
from wheeliekit.identify.shooting import IdentifyOptions, identify
from wheeliekit.models import compose

from independent_sim import continuous_trial, liftoff_trial

TRUE_OFFSET = 0.02  # m
NO_LOSSES = {"chair.rolling_resistance": 0.0, "chair.frontal_area": 0.0}
COUNTS_PER_REV = 2048
TORQUE_CONSTANT = 2.5  # N·m/A at the wheel


@pytest.fixture(scope="module")
def truth(nominal):
    return nominal.replace(**{"user.offset": TRUE_OFFSET, **NO_LOSSES})


@pytest.fixture(scope="module")
def start(nominal):
    return nominal.replace(**NO_LOSSES)  # the offset starts at 0 m


def _imu_log(frame, truth):
    """The frame pitch an IMU zeroed on four wheels on level ground reads: φ − φ0 (the truth's φ0)."""
    out = frame.rename(columns={"phi": "pitch"})
    out["pitch"] = out["pitch"] - compose(truth).phi0
    return out


def _read(frame, path):
    frame.to_csv(path, index=False)
    model = wheelie_model()
    return model, read_log(path, model.channels, model.inputs, model.alternatives)


def test_a_pitch_log_identifies_the_offset(truth, start, tmp_path):
    """The continuous-input wheelie with the IMU's pitch for φ: the offset 0.020008 ± 0.000019 m (truth
    0.02; from φ it is 0.0227 ± 0.0076): φ0 in the reading pins it, and the estimate is consistent
    with it. The same log read as if pitch were φ would be off by φ0 = 0.337 rad."""
    model, log = _read(_imu_log(continuous_trial(truth), truth), tmp_path / "imu.csv")
    r = identify(model, start, log, ["user.offset"], IdentifyOptions(input_hold="foh"))
    print(f"pitch log: offset {r.values[0]:.6f} ± {r.se[0]:.2g} m (truth {TRUE_OFFSET}); warnings {r.warnings}")
    assert r.low[0] <= TRUE_OFFSET <= r.high[0] and not r.warnings
    assert set(r.noise) == {"pitch", "dphi", "theta"}
    fit = r.fit
    assert np.nanmax(np.abs(fit["pitch_residual"])) < 6e-3  # the fitted pitch is φ − φ0 at the estimate


def test_encoder_counts_and_a_motor_current(truth, start, tmp_path, capsys):
    """θ as a 2048-count encoder's counts and τ as a motor current (2.5 N·m/A): the lift-off's offset
    within its interval, and one line when a factor is missing."""
    frame = liftoff_trial(truth, rate=100.0)
    frame["counts"] = np.floor(frame.pop("theta") / (2 * math.pi) * COUNTS_PER_REV)
    frame["current"] = frame.pop("tau") / TORQUE_CONSTANT
    path = tmp_path / "drive.csv"
    frame.to_csv(path, index=False)
    base = ["identify", "--log", str(path), "--estimate", "user.offset", "--input-hold", "foh", "--params"]
    params = tmp_path / "start.toml"
    params.write_text('preset = "agile2009-nominal"\n[chair]\nrolling_resistance = 0.0\nfrontal_area = 0.0\n')
    assert main([*base, str(params), "--counts-per-rev", str(COUNTS_PER_REV), "--torque-constant",
                 str(TORQUE_CONSTANT), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    low, high = out["estimates"]["user.offset"]["ci95"]
    print(f"counts and current: offset {out['estimates']['user.offset']['value']:.5f} m, 95 % [{low:.5f}, {high:.5f}]")
    assert low <= TRUE_OFFSET <= high and set(out["noise"]) == {"phi", "dphi", "theta"}
    assert main([*base, str(params), "--torque-constant", str(TORQUE_CONSTANT)]) == 2
    assert "give --counts-per-rev" in capsys.readouterr().err


def _with_phase_one(frame, truth, seconds=0.6, rate=40.0, seed=3):
    """``seconds`` of samples on four wheels before ``frame``: the frame at rest (φ = φ0 with the IMU's
    noise), the torque rising towards the lift-off's."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds - 1e-9, 1.0 / rate)
    rest = pd.DataFrame({"t": t, "phi": compose(truth).phi0 + rng.normal(0, 1e-3, t.size),
                         "dphi": rng.normal(0, 5e-3, t.size), "theta": rng.normal(0, 2e-3, t.size),
                         "tau": np.linspace(0.0, 60.0, t.size)})
    later = frame.assign(t=frame["t"] + seconds)
    return pd.concat([rest, later], ignore_index=True)


def test_the_liftoff_is_found_in_a_log_that_begins_on_four_wheels(truth, start, tmp_path, capsys):
    """0.6 s on four wheels (24 samples) before the 40 Hz lift-off, which starts from rest at 0.6 s: the
    first sample off the rest level is found, 0.625 s, and from it the offset is 0.0206 ± 0.0024 m
    (truth 0.02); the rear-wheel model fitted to every sample gives −0.093 ± 0.55 m, its residuals
    coloured (p < 1e-50)."""
    model, whole = _read(_with_phase_one(liftoff_trial(truth), truth), tmp_path / "phase1.csv")
    index, at = liftoff(whole)
    print(f"lift-off found at {at:.3f} s (sample {index}); truly at 0.600 s (sample 24)")
    assert index in (24, 25)
    lifted = identify(model, start, whole.window(at, None), ["user.offset"], IdentifyOptions(input_hold="foh"))
    everything = identify(model, start, whole, ["user.offset"], IdentifyOptions(input_hold="foh"))
    print(f"from the lift-off {lifted.values[0]:.4f} ± {lifted.se[0]:.4f} m; with the four-wheel samples "
          f"{everything.values[0]:.4f} ± {everything.se[0]:.4f} m; warnings {everything.warnings}")
    assert lifted.low[0] <= TRUE_OFFSET <= lifted.high[0] and not lifted.warnings
    assert not everything.low[0] <= TRUE_OFFSET <= everything.high[0] or everything.warnings
    capsys.readouterr()
    assert main(["identify", "--log", whole.source, "--estimate", "user.offset", "--input-hold", "foh",
                 "--from-liftoff", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["liftoff_s"] == pytest.approx(at) and "sample(s) on four wheels" in captured.err


def test_a_log_without_a_liftoff_is_refused_in_one_line(truth, tmp_path, capsys):
    frame = _with_phase_one(liftoff_trial(truth), truth).iloc[:20]  # only the four-wheel samples
    path = tmp_path / "rest.csv"
    frame.to_csv(path, index=False)
    assert main(["identify", "--log", str(path), "--estimate", "user.offset", "--from-liftoff"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no lift-off" in err
    assert main(["identify", "--log", str(path), "--estimate", "m4", "--model", "balance", "--from-liftoff"]) == 2
    assert "no phases" in capsys.readouterr().err
