"""The φ-sensor offset study (seed 000 §3.2) against the exact simulator and the
steady state the law predicts."""

import numpy as np
import pytest
from conftest import report

from wheeliekit.control.wheelie import PAPER_K
from wheeliekit.models import compose
from wheeliekit.params import preset
from wheeliekit.robustness.sensor_error import offset_runs, offset_scenario, sensor_error_study, steady_state
from wheeliekit.sim.hybrid import simulate_wheelie
from wheeliekit.sim.scenario import rise_scenario

BODY = compose(preset())


@pytest.fixture(scope="module")
def study():
    return sensor_error_study(BODY, {"paper": PAPER_K}, offsets=(-0.05, -0.02, 0.02, 0.05), gain_scales=(0.8, 1.0),
                              speed_max=0.5)


def test_batch_offset_run_is_the_exact_simulators_run_of_a_law_that_adds_the_offset():
    """The offset as a φ reference in the batch simulator vs sim.hybrid with τ = −K·(φ + δ, φ̇, θ̇) in
    plain Python: final state within 2e-3 (rad, rad/s), same lift-off and no fall or touchdown."""
    delta, t_final = 0.05, 8.0

    def law(t, x, r=0.0):
        return -float(np.dot(PAPER_K, [x[0] + delta, x[1], x[3]]))

    exact = simulate_wheelie(BODY, law, rise_scenario(t_final))
    batch = sensor_error_study(BODY, {"paper": PAPER_K}, offsets=(delta,), gain_scales=(1.0,),
                               t_final=t_final).frame.iloc[0]
    last = exact.frame.iloc[-1]
    assert exact.outcome == "completed" and not (exact.events["kind"] == "touchdown").any()
    assert not batch["reason"].startswith(("fall", "touchdown", "no lift-off", "lean"))
    assert batch["final_phi"] == pytest.approx(last["phi"], abs=2e-3)
    assert batch["final_dtheta"] == pytest.approx(last["dtheta"], abs=2e-3)
    t_lift = exact.events.loc[exact.events["kind"] == "liftoff", "t"].iloc[0]
    assert batch["liftoff_s"] == pytest.approx(t_lift, abs=2e-3)


def test_offset_leaves_the_true_lean_null_and_sets_a_wheel_speed(study):
    """Steady state: true φ(tf) within 1e-4 rad of 0, θ̇(tf) within 1 % of −c·K_φ·δ / (c·K_θ̇)."""
    f = study.frame
    assert (f["final_phi"].abs() < 1e-4).all()
    np.testing.assert_allclose(f["final_dtheta"], f["predicted_dtheta"], rtol=0.01)
    assert (np.sign(f["final_dtheta"]) == -np.sign(f["offset"])).all()


def test_tolerated_offset_is_where_the_predicted_drift_passes_speed_max(study):
    """With speed_max = 0.5 m/s the drift R·K_φ/K_θ̇·|δ| (13.9 m/s per rad for the paper's K) allows
    |δ| = 0.02 rad (0.28 m/s) and not 0.05 rad (0.69 m/s)."""
    drift = BODY.R * PAPER_K[0] / PAPER_K[2]
    allowed = [d for d in (0.02, 0.05) if drift * d <= 0.5]
    assert study.tolerated["paper"] == pytest.approx(max(allowed))
    assert study.first_failure["paper"]["reason"].startswith("runaway wheel speed")
    assert abs(study.first_failure["paper"]["offset"]) == 0.05


def test_scenario_carries_the_offset_as_a_phi_reference():
    sc = offset_scenario(0.03, 10.0)
    assert sc.wheel_speed_reference(0.0) == -0.03 and sc.t_final == 10.0


def test_a_positive_offset_rolls_the_chair_backward():
    """θ > 0 rolls forward; with the paper's K (K_φ/K_θ̇ = 45.5 > 0) δ = +0.02 rad drifts at
    θ̇ = −45.5·0.02 = −0.911 rad/s (backward), δ = −0.02 rad at +0.911 rad/s (forward), within 1 %."""
    runs = offset_runs([(BODY, "paper", PAPER_K, d, 1.0) for d in (0.02, -0.02)])
    ours = [r["final_dtheta"] for r in runs]
    expected = [-PAPER_K[0] * d / PAPER_K[2] for d in (0.02, -0.02)]
    report("θ̇(tf) for δ = +0.02 / −0.02 rad [rad/s]", "−0.911 / +0.911 (−K_φ·δ/K_θ̇)", ours[0], "1 %")
    assert expected[0] == pytest.approx(-0.911, abs=1e-3)
    assert ours[0] < 0 < ours[1]
    np.testing.assert_allclose(ours, expected, rtol=0.01)
    assert all(r["ok"] for r in runs)


def test_with_rolling_resistance_the_chair_leans_into_the_roll_and_drifts_less():
    """f_w = 0.01, the paper's K, δ = +0.01 rad: expected (steady_state) φ = −0.0086 rad and
    θ̇ = −0.430 rad/s (−0.455 without rolling resistance); the simulation within 2e-4 rad and 1 %."""
    nominal = preset()
    rolling = compose(nominal.model_copy(update={"chair": nominal.chair.model_copy(
        update={"rolling_resistance": 0.01})}))
    expected = steady_state(rolling, PAPER_K, 0.01)
    assert expected["phi"] == pytest.approx(-0.0086, abs=5e-5)
    assert expected["dtheta"] == pytest.approx(-0.430, abs=5e-4)
    assert steady_state(BODY, PAPER_K, 0.01)["dtheta"] == pytest.approx(-0.455, abs=5e-4)
    (run,) = offset_runs([(rolling, "paper", PAPER_K, 0.01, 1.0)], t_final=30.0)
    report("lean φ(tf) with f_w = 0.01 [rad]", -0.0086, run["final_phi"], "2e-4 rad")
    report("drift θ̇(tf) with f_w = 0.01 [rad/s]", -0.430, run["final_dtheta"], "1 %")
    assert run["final_phi"] == pytest.approx(expected["phi"], abs=2e-4)
    assert run["final_dtheta"] == pytest.approx(expected["dtheta"], rel=0.01)
    assert run["ok"]
