"""Ramps in a wheelie: the rounded change of slope conserves energy, a held run ends in the slope's
balance, and the batch and exact engines give the same verdicts."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wheeliekit.control.wheelie import paper_gains
from wheeliekit.models import compose
from wheeliekit.models.wheelie import ground_turn, phase2, phase2_energy, slope_balance
from wheeliekit.robustness.ramps import largest_ramp, ramp_runs
from wheeliekit.sim import simulate_wheelie
from wheeliekit.sim.scenario import ramp_scenario
from wheeliekit.robustness.ramps import HELD
from wheeliekit.robustness.wheelie_families import case_metrics

RAMP = 0.0831  # rad, 1:12


@pytest.mark.parametrize("change", [0.15, -0.15])
def test_rolling_over_the_change_of_slope_conserves_energy(nominal, change):
    """τ = F = f_w = 0, the chair rolling on its rear wheels through the rounded change (up or down):
    E = T + V, with V along the ground's profile, stays constant to 1e-8 — which needs the path's
    curvature term and the profile's height to be right."""
    body = compose(nominal)
    body = type(body)(**{**body.to_dict(), "ramp_at": 0.2, "ramp_change": change})
    p = body.to_vector()
    f, energy = phase2(ramp=True), phase2_energy(ramp=True)
    x0 = [0.0, 0.0, 0.0, 4.0]  # upright, rolling at 1.2 m/s toward the change 0.2 m ahead
    sol = solve_ivp(lambda t, x: np.asarray(f(x, 0.0, p, [0, 0])).ravel(), (0, 0.8), x0, method="DOP853",
                    rtol=1e-12, atol=1e-12, max_step=2e-3, dense_output=True)
    E = [float(energy(sol.sol(t), p)) for t in np.linspace(0, 0.8, 81)]
    turned = float(ground_turn()(sol.y[2, -1], p))
    print(f"ground turned by {turned:+.4f} rad; energy drift {np.ptp(E):.2e} J of {abs(E[0]):.1f}")
    assert sol.success and turned == pytest.approx(change, abs=1e-12)  # the chair passed the whole change
    assert np.ptp(E) < 1e-8 * abs(E[0])


@pytest.mark.parametrize("slope", [RAMP, -RAMP])
def test_a_held_run_ends_in_the_slopes_balance(nominal, slope):
    """At constant speed on the ramp the θ row needs τ* = (Mc + Mr)·g·R·sin α and the φ row then
    fixes the body's angle from the vertical, whatever the gains: the run must end there."""
    body = compose(nominal)
    scenario = ramp_scenario(slope, 0.5, body.R)
    run = simulate_wheelie(body, paper_gains(), scenario)
    m = case_metrics(run, scenario, HELD)
    on_slope = compose(nominal.replace(slope=slope))
    phi_star, tau_star = slope_balance(on_slope)
    end = run.frame.iloc[-1]
    print(f"slope {slope:+.4f}: held {m['stable']}, final φ {end['phi']:+.5f} (expected {phi_star - slope:+.5f}), "
          f"τ {end['tau']:+.3f} (expected {tau_star:+.3f}) N·m")
    assert m["stable"], m["reason"]
    assert end["phi"] == pytest.approx(phi_star - slope, abs=2e-3)  # φ is measured in the start (level) frame
    assert end["tau"] == pytest.approx(tau_star, abs=0.3)


def test_batch_and_exact_engines_agree_on_the_ramp_verdicts(nominal):
    body = compose(nominal)
    law = paper_gains()
    law = type(law)(law.K, torque_max=60.0, name="paper")
    slopes = [-0.3, -0.2, -RAMP, RAMP, 0.12, 0.15, 0.2]
    batch = ramp_runs(body, law, slopes, 0.5, engine="batch")
    exact = ramp_runs(body, law, slopes, 0.5, engine="exact")
    print(batch[["slope", "held", "reason"]].to_string())
    assert batch["held"].tolist() == exact["held"].tolist()
    assert batch["held"].any() and not batch["held"].all()  # both verdicts occur
    assert batch["touchdowns"].tolist() == exact["touchdowns"].tolist()


def test_the_steepest_ramp_is_the_edge_between_held_and_not(nominal):
    body = compose(nominal)
    limit = largest_ramp(body, paper_gains(), 0.5, step=0.02, top=0.3)
    runs = limit.runs.set_index("slope")["held"]
    assert runs[limit.up] and not runs[round(limit.up + limit.step, 10)]
    assert limit.to_dict()["max_up_deg"] == pytest.approx(math.degrees(limit.up))


def run(capsys, *args):
    from wheeliekit.cli import main
    code = main(list(args))
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_cli_ramp_scenario_and_its_refusals(capsys, tmp_path):
    code, out, _ = run(capsys, "simulate", "wheelie", "--scenario", "ramp", "--slope", "0.0831",
                       "--torque-max", "60", "--out", str(tmp_path / "ok"), "--json")
    payload = json.loads(out)
    assert code == 0 and payload["ramp_limit"]["max_up"] > 0.0831 and payload["cases"][0]["stable"]
    for args in (["--scenario", "ramp", "--slope", "0.7"], ["--scenario", "ramp", "--slope", "nan"],
                 ["--scenario", "ramp", "--slope", "0.1", "--speed", "-1"], ["--scenario", "ramp"],
                 ["--slope", "0.1"]):
        folder = tmp_path / "bad"
        code, out, err = run(capsys, "simulate", "wheelie", *args, "--out", str(folder))
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, (args, err)
        assert not folder.exists()


def test_the_fitting_table_carries_the_steepest_ramps_and_their_criterion(nominal):
    from wheeliekit.robustness.fitting import fitting_table
    from wheeliekit.robustness.ramps import largest_ramps
    from wheeliekit.control.state_feedback import StateFeedback
    offsets = [-0.05, 0.0]
    table = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, offsets=offsets, min_ramp=4.8, curbs=False)
    f = table.frame
    law = StateFeedback(paper_gains().K, torque_max=60.0)
    bodies = [compose(nominal.replace(**{"user.offset": d})) for d in offsets]
    for (_, row), ramp in zip(f.iterrows(), largest_ramps(bodies, law)):
        assert row["max_ramp_up_deg"] == pytest.approx(math.degrees(ramp.up))
        assert row["max_ramp_deg"] == pytest.approx(min(math.degrees(ramp.up), math.degrees(ramp.down)))
    assert f["ramp_ok"].tolist() == (f["max_ramp_deg"] >= 4.8).tolist()
    assert not f["ramp_ok"].iloc[0] and f["ramp_ok"].iloc[1]  # −5 cm holds only 4.0° uphill: fails 1:12
    assert (f["ok"] == f["torque_ok"] & f["ocp_feasible"] & f["margin_ok"] & f["ramp_ok"]).all()
