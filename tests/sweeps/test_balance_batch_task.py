"""The balance scenario task's batch path: a chunk of the quick study's points goes through one
batch-simulator call, and every point keeps the exact simulator's verdict. The batch only decides
points it finds clearly stable; the rest (falls, not settled, near a bound) are run exactly, and
specs the batch does not take (pulsed scenarios, sliding modes, firmware, sampled laws, limit
searches) run point by point as before."""

import numpy as np
import pytest

from wheeliekit.sim import batch as batch_module
from wheeliekit.sweeps import expand
from wheeliekit.sweeps.registry import task_of
from wheeliekit.sweeps.shipped import load_shipped
from wheeliekit.sweeps.tasks import balance_simulate
from wheeliekit.sweeps.tasks.balance_simulate import BALANCE_METRICS, BATCH_CHUNK, BalanceSimulate
from wheeliekit.sweeps.tasks.base import Context
from wheeliekit.sweeps.worker import evaluate_chunk

# 20 (m4 [kg], l4 [m]) points of the quick study's 15 × 14 grid: its corners and interior, and both
# sides of its stable/unstable boundary (l4 0.60–0.72): 4 falls, 4 not settled — (100, 0.72) ends
# with |θ̇3| = 0.045 rad/s, just inside the 0.05 rad/s band, but θ3 outside its 0.02 rad one.
POINTS = {(50.0, 0.20), (190.0, 0.20), (120.0, 0.44), (80.0, 0.32), (160.0, 0.52), (100.0, 0.60),
          (190.0, 0.56), (190.0, 0.60), (190.0, 0.64), (180.0, 0.64), (180.0, 0.68), (170.0, 0.64),
          (170.0, 0.72), (130.0, 0.64), (130.0, 0.68), (60.0, 0.68), (60.0, 0.72), (50.0, 0.68),
          (100.0, 0.72), (150.0, 0.68)}
# Tolerances of the batch's figures on the points it decides (stable ones; the others are the exact
# run's own). max_abs_theta3 and max_abs_voltage are maxima of the same signals sampled on different
# grids — the exact run every 10 ms, the batch at t = 0 and its step ends (1.25 ms at first, then
# 20 ms) — so they may differ by the signal's change over a sample; here both peak at t = 0 (the
# 0.1 rad release, the voltage saturated at 24 V), measured equal. 1e-3 rad is 1 % of the 0.1 rad
# tilt, 0.05 V 0.2 % of the 24 V bound. The final state of a settled run is near 0 in both:
# measured within 2e-4 (the batch's 1e-6 step tolerance vs LSODA's rtol 1e-7), checked within 1e-3.
THETA_TOL, VOLT_TOL, FINAL_TOL = 1e-3, 0.05, 1e-3


def chosen_points(spec):
    """The points of ``spec`` (the quick study) at POINTS, as (inputs, extra) cases."""
    cases = [(p.inputs, None) for p in expand(spec) if (round(p.inputs["m4"], 6), round(p.inputs["l4"], 6)) in POINTS]
    assert len(cases) == len(POINTS)
    return cases


@pytest.fixture
def exact_runs(monkeypatch):
    """Records the inputs of every exact run (BalanceSimulate.run) made while the test runs."""
    ran = []
    real = BalanceSimulate.run

    def counted(self, ctx, inputs, extra=None):
        ran.append(dict(inputs))
        return real(self, ctx, inputs, extra)
    monkeypatch.setattr(BalanceSimulate, "run", counted)
    return ran


def test_quick_points_batch_verdicts_equal_the_exact_simulators(exact_runs, monkeypatch):
    spec = load_shipped("quick")
    task = task_of(spec)
    assert isinstance(task, BalanceSimulate) and task.batch_supported(spec)
    assert task.chunk_size(spec) == BATCH_CHUNK
    cases = chosen_points(spec)
    ctx = Context(spec, task)
    exact = [task.run(ctx, inputs) for inputs, _ in cases]
    assert sum(not e["stable"] for e in exact) == 8  # the subset does reach the boundary
    exact_runs.clear()
    calls = []
    real_batch = batch_module.simulate_batch
    monkeypatch.setattr(batch_module, "simulate_batch", lambda *a, **k: calls.append(a[1].shape[1]) or real_batch(*a, **k))
    found = task.batch(ctx, cases)
    assert calls == [len(cases)]  # one batch call for the whole chunk
    # only the points the exact simulator finds unstable were run exactly: the batch decided the rest
    assert sorted((i["m4"], i["l4"]) for i in exact_runs) == sorted(
        (inputs["m4"], inputs["l4"]) for (inputs, _), e in zip(cases, exact) if not e["stable"])
    for (inputs, _), e, b in zip(cases, exact, found):
        assert set(b) == set(BALANCE_METRICS)
        where = (inputs["m4"], inputs["l4"])
        assert (b["stable"], b["reason"]) == (e["stable"], e["reason"]), where
        assert abs(b["max_abs_theta3"] - e["max_abs_theta3"]) <= THETA_TOL, where
        assert abs(b["max_abs_voltage"] - e["max_abs_voltage"]) <= VOLT_TOL, where
        for k in ("final_v", "final_omega", "final_dtheta3", "final_theta3"):
            assert abs(b[k] - e[k]) <= FINAL_TOL, (where, k)


def test_a_chunk_through_the_worker_records_every_point_and_a_bad_one_fails_alone():
    spec = load_shipped("quick")
    cases = chosen_points(spec)[:3]
    bad = {"point_id": "bad", "inputs": {**cases[0][0], "m4": -5.0}}
    points = [bad, *({"point_id": f"p{k}", "inputs": inputs} for k, (inputs, _) in enumerate(cases))]
    records = evaluate_chunk(spec.model_dump_json(), points)
    assert records[0]["status"] == "failed" and "m4" in records[0]["error"]
    assert all(r["status"] == "done" and set(r["metrics"]) == set(spec.metrics) for r in records[1:])
    assert all(r["wall_s"] > 0 for r in records)


def _no_batch(*args, **kwargs):
    raise AssertionError("the batch simulator was called")


def test_a_spec_the_batch_does_not_take_runs_point_by_point_as_before(monkeypatch, exact_runs):
    quick = load_shipped("quick")
    task = task_of(quick)
    for update in ({"scenario": "push-50N"}, {"discrete": 0.02}, {"scenario": "trajectory"}):
        other = quick.model_copy(update=update)
        assert not task.batch_supported(other) and task.chunk_size(other) is None, update
    limit = quick.model_copy(update={"limit": {"name": "theta3_0", "low": 0.0, "high": 0.4, "tol": 0.01}})
    assert not task.batch_supported(limit) and task.chunk_size(limit) is None
    pulsed = quick.model_copy(update={"scenario": "push-50N"})
    cases = chosen_points(pulsed)
    cases = [cases[0], cases[-1]]
    ctx = Context(pulsed, task)
    before = [task.run(ctx, inputs) for inputs, _ in cases]
    monkeypatch.setattr(batch_module, "simulate_batch", _no_batch)
    exact_runs.clear()
    points = [{"point_id": f"p{k}", "inputs": inputs} for k, (inputs, _) in enumerate(cases)]
    records = evaluate_chunk(pulsed.model_dump_json(), points)
    assert len(exact_runs) == len(cases)
    for r, b in zip(records, before):
        assert r["status"] == "done" and r["metrics"] == {k: b[k] for k in pulsed.metrics}


def test_a_sliding_mode_point_in_a_batch_chunk_runs_exactly(exact_runs):
    quick = load_shipped("quick")
    mixed = quick.model_copy(update={"controllers": ["lqr", "smc"]})
    task = task_of(mixed)
    assert task.batch_supported(mixed)
    ctx = Context(mixed, task)
    lqr = {**chosen_points(quick)[0][0], "controller": "lqr"}
    smc = {**lqr, "controller": "smc"}
    assert balance_simulate.BalanceSimulate.batch_law(ctx.controller("smc", "joystick")) is None
    before = task.run(ctx, smc)
    exact_runs.clear()
    found = task.batch(ctx, [(lqr, None), (smc, None)])
    assert [i["controller"] for i in exact_runs] == ["smc"]  # the lqr point was the batch's
    assert found[1] == before
    assert found[0]["stable"] and found[0]["reason"] == "ok"


def test_the_screen_needs_room_inside_every_bound():
    def result(final_theta3=0.0, final_rate=0.0, peak=0.1, fell=False, finite=True):
        final = np.array([[0.0], [0.0], [final_rate], [final_theta3]])
        return batch_module.BatchResult(final, np.array([peak]), np.array([24.0]), np.array([0.0]),
                                        np.array([fell]), np.array([finite]), np.array([500.0]))
    assert balance_simulate.screened_stable(result())[0]
    for bad in ({"final_theta3": 0.011}, {"final_rate": -0.026}, {"peak": 0.46}, {"fell": True},
                {"finite": False}):
        assert not balance_simulate.screened_stable(result(**bad))[0], bad
