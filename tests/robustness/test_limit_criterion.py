"""The stability criterion's readings (fall angle, the motors' saturation, a peak-voltage bound) and a
limits study's [criterion]: unset they are today's criterion; set, they change what they should."""

import numpy as np
import pytest

from wheeliekit.robustness.balance_limits import BalanceCriterion
from wheeliekit.sim.batch import BatchResult
from wheeliekit.sweeps.shipped import load_shipped
from wheeliekit.sweeps.spec import StudySpec


def result(voltage, theta3_rate=0.0):
    n = len(voltage)
    return BatchResult(final=np.vstack([np.zeros((2, n)), np.full((1, n), theta3_rate), np.zeros((1, n))]),
                       max_abs_theta3=np.full(n, 0.1), max_abs_voltage=np.asarray(voltage, float),
                       saturated_fraction_end=np.zeros(n), fell=np.zeros(n, bool), finite=np.ones(n, bool),
                       steps=np.ones(n))


def test_a_peak_voltage_bound_fails_the_runs_that_reach_it():
    res = result([10.0, 19.2, 24.0])
    assert BalanceCriterion().judge(res)[0].tolist() == [True, True, True]
    ok, why = BalanceCriterion(peak_voltage=19.2).judge(res)
    assert ok.tolist() == [True, False, False] and why.tolist() == ["ok", "saturation", "saturation"]


def test_an_unset_criterion_keeps_the_shipped_studies_and_their_hashes():
    spec = load_shipped("table64")
    assert spec.criterion is None and "criterion" not in spec.canonical()
    assert spec.spec_hash == "d5e1fbdcdc99d1cc"  # as before [criterion] existed
    given = StudySpec.model_validate({**spec.model_dump(), "criterion": {"u_max": 19.2}})
    assert given.spec_hash != spec.spec_hash
    assert given.criterion.balance_criterion() == BalanceCriterion(u_max=19.2)


def test_criterion_is_refused_outside_a_limits_study():
    with pytest.raises(ValueError, match="criterion"):
        StudySpec.model_validate({"name": "x", "plant": "balance", "modes": ["joystick"],
                                  "axes": [{"name": "m4", "values": [80.0]}], "criterion": {"t_final": 5.0}})


def test_a_studys_criterion_reaches_the_bisection(tmp_path):
    """PI Freerun chassis tilt at rest (Table 6.1): 0.222 rad shipped; with the motors saturating at
    19.2 V the tilt the chair recovers from is smaller."""
    from wheeliekit.sweeps import run_study
    from wheeliekit.sweeps.results import results_frame

    limits = {}
    for name, criterion in (("shipped", None), ("sat", {"u_max": 19.2})):
        spec = StudySpec.model_validate({**load_shipped("table61").model_dump(), "controllers": ["pi"],
                                         "certify": False, "criterion": criterion})
        run_study(spec, tmp_path / name, workers=1)
        frame, _ = results_frame(tmp_path / name)
        cell = frame[(frame["condition"].astype(str) == "1") & (frame["quantity"] == "chassis_longitudinal_lean")]
        limits[name] = float(cell["limit"].iloc[0])
    print(limits)
    assert limits["shipped"] == pytest.approx(0.222, abs=0.002)
    assert limits["sat"] < limits["shipped"] - 0.02
