"""The input as it was applied: a closed-loop wheelie whose controller acts continuously, simulated by
a simulator written for the tests from eqs 34/38 (independent_sim, not the package's), logged at 100 Hz, identified with the
logged torque interpolated between samples (foh) and held (zoh)."""

import numpy as np
import pytest

from wheeliekit.identify.log import read_log
from wheeliekit.identify.models import wheelie_model
from wheeliekit.identify.shooting import IdentifyOptions, identify
from wheeliekit.models import compose

from independent_sim import continuous_trial, liftoff_trial  # the test's own simulator of eqs 34/38

TRUE_JC_SCALE = 1.5


NO_LOSSES = {"chair.rolling_resistance": 0.0, "chair.frontal_area": 0.0}


def _written(frame, folder, name):
    """``frame`` written as the trial CSV ``name`` in ``folder`` and read back: (model, log)."""
    path = folder / name
    frame.to_csv(path, index=False)
    model = wheelie_model()
    return model, read_log(path, model.channels, model.inputs, model.alternatives)


@pytest.fixture(scope="module")
def trial(nominal, tmp_path_factory):
    truth = nominal.replace(**{"reading.jc_scale": TRUE_JC_SCALE, **NO_LOSSES})
    model, log = _written(continuous_trial(truth), tmp_path_factory.mktemp("trial"), "continuous.csv")
    return model, nominal.replace(**NO_LOSSES), log


def test_the_test_simulator_is_eqs_34_38(nominal):
    """The equations written above agree with the package's phase 2 (a check of the test, not of it)."""
    from wheeliekit.models.wheelie import phase2
    b = compose(nominal.replace(**NO_LOSSES))
    x, tau = [0.1, -0.3, 0.5, 1.2], 20.0
    m11, m12, m22 = b.JR + (b.Mr + b.Mc) * b.R ** 2, b.Mc * b.R * b.l * np.cos(x[0]), b.Jc + b.Mc * b.l ** 2
    f = np.array([tau + b.Mc * b.R * b.l * x[1] ** 2 * np.sin(x[0]), -tau + b.Mc * b.g * b.l * np.sin(x[0])])
    ddtheta, ddphi = np.linalg.solve([[m11, m12], [m12, m22]], f)
    ours = np.asarray(phase2()(x, tau, b.to_vector(), [0, 0])).ravel()
    assert ours == pytest.approx([x[1], ddphi, x[3], ddtheta], rel=1e-10)


def test_a_continuous_input_is_identified_with_foh(trial):
    """foh: 1.4986 ± 0.0103 (truth 1.5); zoh, whose held torque is the wrong input between samples,
    leaves more unexplained and doubles the standard error (1.5067 ± 0.0196), and its residuals are
    not white."""
    model, start, log = trial
    results = {hold: identify(model, start, log, ["reading.jc_scale"], IdentifyOptions(input_hold=hold))
               for hold in ("zoh", "foh")}
    for hold, r in results.items():
        print(f"{hold}: jc_scale {r.values[0]:.4f} ± {r.se[0]:.4f} (truth {TRUE_JC_SCALE})")
    foh, zoh = results["foh"], results["zoh"]
    assert foh.low[0] <= TRUE_JC_SCALE <= foh.high[0] and not foh.warnings
    assert foh.se[0] < 0.7 * zoh.se[0]
    # the held torque leaves the gyro's residuals coloured (p 3e-98), and the output says so
    assert zoh.whiteness["dphi"]["coloured"] and not any(row["coloured"] for row in foh.whiteness.values())
    assert any("dphi (Ljung–Box p" in w and "--input-hold foh" in w for w in zoh.warnings)


def test_the_command_takes_the_input_hold(trial, capsys):
    from wheeliekit.cli import main

    _, _, log = trial
    assert main(["identify", "--log", log.source, "--estimate", "reading.jc_scale", "--input-hold", "foh",
                 "--json"]) == 0
    capsys.readouterr()
    assert main(["identify", "--log", log.source, "--estimate", "reading.jc_scale", "--input-hold", "spline"]) == 2
    assert "unknown input hold 'spline'" in capsys.readouterr().err


def test_the_coverage_check_on_the_trial_itself(trial):
    """40 trials made from the estimate (its fitted motion, the residuals resampled): with white sensor
    noise the Gauss–Newton intervals hold their value about 95 % of the time and are left as they are;
    a coverage below 90 % would widen them and say so."""
    model, start, log = trial
    plain = identify(model, start, log, ["reading.jc_scale"], IdentifyOptions(input_hold="foh"))
    checked = identify(model, start, log, ["reading.jc_scale"], IdentifyOptions(input_hold="foh", coverage=40))
    report = checked.coverage["reading.jc_scale"]
    print(report)
    assert checked.coverage["trials"] == 40 and report["coverage"] >= 0.85 and abs(report["bias_se"]) < 0.5
    assert checked.se[0] == pytest.approx(plain.se[0] * report["widened_by"], rel=1e-9)
    assert (report["widened_by"] > 1.0) == any("widened" in w for w in checked.warnings)


TRUE_OFFSET = 0.02  # m


@pytest.fixture(scope="module")
def liftoff_log(nominal, tmp_path_factory):
    truth = nominal.replace(**{"user.offset": TRUE_OFFSET, **NO_LOSSES})
    return _written(liftoff_trial(truth), tmp_path_factory.mktemp("trial"), "liftoff40.csv")


def test_a_liftoff_logged_at_40_hz(nominal, liftoff_log):
    """A continuous lift-off logged at 40 Hz (121 samples), the offset estimated from 0 m (truth
    0.02 m): foh 0.0202 ± 0.0023 m, its residuals white; zoh 0.098 ± 0.0089 m, 9 standard errors off,
    and every channel's residuals coloured (p < 1e-12) — the warning that says so."""
    model, log = liftoff_log
    start = nominal.replace(**NO_LOSSES)
    foh = identify(model, start, log, ["user.offset"], IdentifyOptions(input_hold="foh"))
    zoh = identify(model, start, log, ["user.offset"], IdentifyOptions(input_hold="zoh"))
    for name, r in (("foh", foh), ("zoh", zoh)):
        print(f"{name}: offset {r.values[0]:.4f} ± {r.se[0]:.4f} m (truth {TRUE_OFFSET}); Ljung–Box p "
              + ", ".join(f"{c} {row['p']:.1e}" for c, row in r.whiteness.items()))
    assert foh.low[0] <= TRUE_OFFSET <= foh.high[0] and not foh.warnings
    assert not zoh.low[0] <= TRUE_OFFSET <= zoh.high[0]  # the wrong hold: biased and confident …
    assert any("not white" in w and "--input-hold foh" in w for w in zoh.warnings)  # … and flagged
