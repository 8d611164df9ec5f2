import numpy as np
import pytest

from conftest import report
from wheeliekit.control.wheelie import PAPER_K, paper_gains, reduced_linear_model, wheelie_lqr
from wheeliekit.ocp.gain_tuning import TuningOptions, tune_gains
from wheeliekit.reports.verdicts import TOLERANCES  # the reproduction table's, too
from wheeliekit.sim import rise_scenario, simulate_wheelie

PAPER_J_CLOSED = 1000.2  # N²·s, paper §5.3


@pytest.fixture(scope="module")
def tuned(nominal_body):
    return tune_gains(nominal_body)


def test_tuned_J_between_open_loop_and_6_percent_above(tuned):
    ratio = tuned.J / tuned.J_open
    report("tuned J / J_open", 1000.2 / 964.3, ratio, "1 ≤ ratio ≤ 1.06")
    assert tuned.success
    assert tuned.J >= tuned.J_open and ratio <= TOLERANCES["tuned J / open-loop J"].high


def test_tuned_gains_near_the_papers(tuned):
    report("K1", PAPER_K[0], tuned.K[0], "±5 %")
    report("K2", PAPER_K[1], tuned.K[1], "±5 %")
    report("K3", PAPER_K[2], tuned.K[2], "±15 %")
    assert tuned.K[0] == pytest.approx(PAPER_K[0], rel=TOLERANCES["tuned K1"].rel)
    assert tuned.K[1] == pytest.approx(PAPER_K[1], rel=TOLERANCES["tuned K2"].rel)
    assert tuned.K[2] == pytest.approx(PAPER_K[2], rel=TOLERANCES["tuned K3"].rel)


def test_papers_K_stabilises_our_model_at_the_published_effort(nominal_body, tuned):
    A, B = reduced_linear_model(nominal_body)
    assert (np.linalg.eigvals(A - B @ PAPER_K[None, :]).real < 0).all()
    run = simulate_wheelie(nominal_body, paper_gains(), rise_scenario())
    J = run.effort(0, 5.0)
    report("closed-loop J with the paper's K", PAPER_J_CLOSED, J, "±1 %")
    assert J == pytest.approx(PAPER_J_CLOSED, rel=TOLERANCES["closed-loop J with the paper's K"].rel)
    assert tuned.J_paper == pytest.approx(J, rel=2e-3)  # collocated and simulated agree


def test_tuned_gains_hold_in_the_hybrid_simulation(nominal_body, tuned):
    run = simulate_wheelie(nominal_body, tuned.controller(), rise_scenario())
    assert run.outcome == "completed"
    assert run.effort(0, 5.0) == pytest.approx(tuned.J, rel=2e-3)
    last = run.frame.iloc[-1]
    assert abs(last["phi"]) < 0.01 and abs(last["dtheta"]) < 0.1


def test_lqr_baseline_stabilises(nominal_body):
    lqr = wheelie_lqr(nominal_body)
    assert all(p < 0 for p in lqr.meta["poles_real"])
    run = simulate_wheelie(nominal_body, lqr, rise_scenario())
    assert run.outcome == "completed" and abs(run.frame["phi"].iloc[-1]) < 0.01


def test_torque_bound_in_tuning(nominal_body, tuned):
    bounded = tune_gains(nominal_body, TuningOptions(torque_max=90.0))
    assert bounded.success and bounded.J >= tuned.J - 1e-6
    assert -bounded.K[0] * nominal_body.phi0 <= 90.0 + 1e-6
