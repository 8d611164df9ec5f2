"""The batch hybrid simulator (sim.wheelie_batch) against the exact one (sim.hybrid, event-located
DOP853 at rtol 1e-8): same verdicts, J_rise within 0.5 %, event times within 1 ms, final state
within 1e-4, and case_metrics' other metrics on the same 5 ms samples."""

import numpy as np
import pytest

from wheeliekit.control.state_feedback import StateFeedback
from wheeliekit.control.wheelie import paper_gains
from wheeliekit.models import compose
from wheeliekit.robustness.wheelie_families import (StabilityCriterion, case_metrics, family_cases, grid_cases,
                                                    simulate_cases_batch, wheelie_controller)
from wheeliekit.sim import Scenario, Step, seed000_scenario, simulate_wheelie
from wheeliekit.sim.wheelie_batch import WheelieBatchOptions, simulate_wheelie_batch

J_REL, EVENT_S, FINAL_ABS = 5e-3, 1e-3, 1e-4  # the acceptance tolerances
PEAK_ABS, PHI_ABS, SETTLE_S = 1e-3, 1e-5, 0.005  # N·m, rad, s (one sample)


def reason_kind(reason: str) -> str:
    """'fall at t = 0.412 s (...)' → 'fall'; 'not settled: |φ(tf)| = ...' → 'not settled'."""
    return reason.split(" at t =")[0].split(":")[0]


def event_times(run) -> dict:
    ev = run.events
    t = {k: ev.loc[ev["kind"] == k, "t"].to_numpy() for k in ("liftoff", "touchdown", "fall")}
    nan = float("nan")
    return {"liftoff_s": t["liftoff"][0] if t["liftoff"].size else nan,
            "last_liftoff_s": t["liftoff"][-1] if t["liftoff"].size else nan,
            "touchdown_s": t["touchdown"][0] if t["touchdown"].size else nan,
            "fall_s": t["fall"][0] if t["fall"].size else nan, "touchdowns": t["touchdown"].size}


def same_or_both_nan(a, b, tol) -> bool:
    return (np.isnan(a) and np.isnan(b)) or abs(a - b) <= tol


def compare(label, run, exact, batch, res, i):
    """Assert one lane of a batch run against the exact run of the same case, printing both."""
    ev = event_times(run)
    final = run.frame.iloc[-1][["phi", "dphi", "theta", "dtheta"]].to_numpy(float)
    d_final = float(np.max(np.abs(final - res.final[:, i])))
    d_J = abs(batch["J_rise"] / exact["J_rise"] - 1) if exact["J_rise"] else abs(batch["J_rise"])
    print(f"{label}: verdict exact {exact['stable']} '{exact['reason']}' / batch {batch['stable']} "
          f"'{batch['reason']}'; J_rise {exact['J_rise']:.6g} / {batch['J_rise']:.6g} (rel {d_J:.1e}, tol {J_REL}); "
          f"final-state difference {d_final:.1e} (tol {FINAL_ABS})")
    assert batch["stable"] == exact["stable"]
    assert reason_kind(batch["reason"]) == reason_kind(exact["reason"])
    assert d_J <= J_REL
    assert d_final <= FINAL_ABS
    got = {"liftoff_s": res.liftoff_s[i], "last_liftoff_s": res.last_liftoff_s[i],
           "touchdown_s": res.touchdown_s[i], "fall_s": res.fall_s[i]}
    for key, t_exact in ev.items():
        if key == "touchdowns":
            assert res.touchdowns[i] == t_exact, (key, t_exact, res.touchdowns[i])
            continue
        print(f"  {key}: exact {t_exact:.6f} s, batch {got[key]:.6f} s (tol {EVENT_S} s)")
        assert same_or_both_nan(t_exact, got[key], EVENT_S), key
    for key, tol in (("peak_torque", PEAK_ABS), ("peak_torque_rise", PEAK_ABS),
                     ("peak_phi_after_push", PHI_ABS), ("settle_rise_s", SETTLE_S),
                     ("settle_speed_s", SETTLE_S), ("settle_push_s", SETTLE_S)):
        assert same_or_both_nan(exact[key], batch[key], tol), (key, exact[key], batch[key], tol)


def check_cases(label, cases, controller, scenario):
    criterion = StabilityCriterion()
    bodies = [compose(c.params) for c in cases]
    metrics, res = simulate_cases_batch(bodies, controller, scenario, criterion)
    assert (res.overflow == 0).all()
    for i, (case, body) in enumerate(zip(cases, bodies)):
        run = simulate_wheelie(body, controller, scenario)
        compare(f"{label} {case.family} {case.value}", run, case_metrics(run, scenario, criterion),
                metrics[i], res, i)


@pytest.mark.parametrize("torque_max", [None, pytest.param(100.0, marks=pytest.mark.slow)])
def test_families_with_the_papers_gains(nominal, torque_max):
    check_cases(f"paper τmax={torque_max}", family_cases(nominal, "all"), paper_gains(torque_max),
                seed000_scenario())


@pytest.mark.parametrize("torque_max", [None, 100.0])
def test_grid_sample_with_the_papers_gains(nominal, torque_max):
    grid = grid_cases(nominal)  # the corners of mass × stature × offset and the nominal user
    picks = [c for c in grid if c.nominal or c.value in ("60/1.6/0.1", "90/1.9/-0.05", "60/1.9/0.1")]
    assert len(picks) == 4
    check_cases(f"paper grid τmax={torque_max}", picks, paper_gains(torque_max), seed000_scenario())


@pytest.mark.parametrize("gains, torque_max", [("lqr", None), ("lqr", 100.0), ("tuned", None), ("tuned", 100.0)])
def test_lqr_and_tuned_gains_on_a_subset(nominal, gains, torque_max):
    cases = [c for c in family_cases(nominal, "all") if c.value in (60.0, 0.1)] + [family_cases(nominal, "mass")[1]]
    check_cases(f"{gains} τmax={torque_max}", cases, wheelie_controller(gains, compose(nominal), torque_max),
                seed000_scenario())


def pushed(force: float) -> Scenario:
    """seed000 with a harder push (N, forward > 0) for 0.1 s at 10 s."""
    return Scenario(f"push {force:g} N", 15.0, 5.0, (Step(5.0, 1.0),), (Step(10.0, force, 10.1),), 1.0)


EVENT_CASES = {  # each case's exact events: see the printed lines
    "touchdown, lifts again at once": (paper_gains(), pushed(2000.0)),
    "touchdown, lifts again later": (paper_gains(), pushed(-1500.0)),
    "saturated below the lift-off torque": (paper_gains(43.0), seed000_scenario()),
    "late lift-off inside a step, then a fall": (StateFeedback(np.array([-100.0, -30.0, -7.6])), seed000_scenario()),
    "negative damping: a fall": (StateFeedback(np.array([-346.42, 20.0, -7.6063])), seed000_scenario()),
}


@pytest.mark.parametrize("name", list(EVENT_CASES))
def test_events_are_located_like_the_exact_simulator(nominal_body, name):
    controller, scenario = EVENT_CASES[name]
    criterion = StabilityCriterion()
    metrics, res = simulate_cases_batch([nominal_body], controller, scenario, criterion)
    run = simulate_wheelie(nominal_body, controller, scenario)
    print(name, "— exact events:", list(zip(run.events["kind"], run.events["t"].round(6))))
    compare(name, run, case_metrics(run, scenario, criterion), metrics[0], res, 0)
    assert metrics[0]["reason"] != "ok"  # each of these is a failure the verdict must name


def test_chunks_and_mixed_lanes_give_the_same_numbers(nominal):
    """Lanes with different users, controllers and scenarios in one call, in chunks of 2, equal
    each lane run alone."""
    cases = family_cases(nominal, "offset")
    bodies = [compose(c.params) for c in cases]
    laws = [paper_gains(), paper_gains(100.0), wheelie_controller("lqr", compose(nominal)), paper_gains()]
    scenarios = [seed000_scenario(), pushed(300.0), seed000_scenario(), Scenario("rise", 5.0, 5.0)]
    mixed = simulate_wheelie_batch(bodies, laws, scenarios, WheelieBatchOptions(lanes_per_chunk=2))
    for i in range(len(bodies)):
        alone = simulate_wheelie_batch([bodies[i]], laws[i], scenarios[i])
        for key in ("final", "J_rise", "peak_torque", "settle_rise_s", "t_end", "liftoff_s"):
            a, b = np.asarray(getattr(mixed, key))[..., i], np.asarray(getattr(alone, key))[..., 0]
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12, equal_nan=True, err_msg=key)
    assert mixed.t_end[3] == 5.0  # the rise alone ends at its own final time


def test_recorded_samples_are_the_exact_simulators_samples(nominal_body):
    """record=True returns the sim.hybrid frame columns on the same 5 ms grid."""
    scenario = seed000_scenario()
    res = simulate_wheelie_batch([nominal_body], paper_gains(), scenario, record=True)
    frame, exact = res.series[0], simulate_wheelie(nominal_body, paper_gains(), scenario).frame
    assert list(frame.columns) == list(exact.columns) and len(frame) == len(exact)
    np.testing.assert_array_equal(frame["t"].to_numpy(), exact["t"].to_numpy())
    for col, tol in (("phi", 1e-4), ("dphi", 1e-4), ("dtheta", 1e-4), ("tau", 2e-3)):
        diff = float(np.max(np.abs(frame[col] - exact[col])))
        print(f"{col}: largest sample difference {diff:.1e} (tolerance {tol})")
        assert diff < tol


@pytest.mark.slow
@pytest.mark.parametrize("gains", ["paper", "tuned", "lqr"])
@pytest.mark.parametrize("torque_max", [None, 100.0])
def test_full_cross_product(nominal, gains, torque_max):
    """All 10 family members and all 36 grid points, each gain set, saturated and not."""
    check_cases(f"{gains} τmax={torque_max}", family_cases(nominal, "all") + grid_cases(nominal),
                wheelie_controller(gains, compose(nominal), torque_max), seed000_scenario())
