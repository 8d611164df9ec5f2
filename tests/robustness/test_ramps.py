"""Ramps in a wheelie: the rounded change of slope conserves energy, a run that stays up ends in the
slope's balance, the batch and exact engines give the same verdicts, and "held" means what a clinician
reads: the chair climbs at the commanded speed, it does not stall at the foot or roll back."""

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
    print(f"slope {slope:+.4f}: stayed up {m['stable']}, final φ {end['phi']:+.5f} (expected {phi_star - slope:+.5f}), "
          f"τ {end['tau']:+.3f} (expected {tau_star:+.3f}) N·m")
    assert m["stable"], m["reason"]
    assert end["phi"] == pytest.approx(phi_star - slope, abs=2e-3)  # φ is measured in the start (level) frame
    assert end["tau"] == pytest.approx(tau_star, abs=0.3)


def test_batch_and_exact_engines_agree_on_the_ramp_verdicts(nominal):
    body = compose(nominal)
    law = paper_gains()
    law = type(law)(law.K, torque_max=60.0, name="paper")
    slopes = [-0.3, -0.2, -0.04, 0.04, RAMP, 0.15, 0.2]
    batch = ramp_runs(body, law, slopes, 0.5, engine="batch")
    exact = ramp_runs(body, law, slopes, 0.5, engine="exact")
    print(batch[["slope", "held", "reason", "climbed_m", "final_speed", "rollback_m"]].to_string())
    assert batch["held"].tolist() == exact["held"].tolist()
    assert batch["reason"].tolist() == exact["reason"].tolist()
    assert batch["held"].any() and not batch["held"].all()  # both verdicts occur
    assert batch["touchdowns"].tolist() == exact["touchdowns"].tolist()
    held = batch["held"].to_numpy()
    for column in ("climbed_m", "final_speed", "rollback_m"):  # the figures the verdict is made of
        assert batch.loc[held, column].to_numpy() == pytest.approx(exact.loc[held, column].to_numpy(), abs=2e-3)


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
    # the paper's gains have no integral action on the wheel speed: on a 1:12 ramp the chair settles at
    # 0.436 m/s for the 0.5 m/s asked, outside the ±10 % band — not held, and the limit says why
    case, limit = payload["cases"][0], payload["ramp_limit"]
    assert code == 0 and not case["stable"] and case["reason"] == "speed"
    assert 0.43 < 0.305 * case["final_dtheta"] < 0.45
    assert limit["max_up"] == pytest.approx(0.06) and (limit["up_reason"], limit["up_bound"]) == ("speed", "controller")
    from conftest import visible_text
    page = visible_text((tmp_path / "ok" / "wheelie.html").read_text(encoding="utf-8"))
    assert "Closed-loop wheelie: ramp scenario" in page  # the page says what ran, not the seed's scenario
    assert "θ̇_r = 1.64 rad/s (0.50 m/s) from 5 s; the ground's slope changes by +0.0831 rad (+4.76°, uphill)" in page
    assert "|τ| ≤ 60 N·m; user 75 kg, 1.75 m, shoulder–axle offset +0.000 m" in page and "push for" not in page
    from conftest import figure_labels, page_figures
    figures = page_figures((tmp_path / "ok" / "wheelie.html").read_text(encoding="utf-8"))
    labels = set().union(*map(figure_labels, figures))
    assert "75 kg, 1.75 m, offset +0.000 m" in labels and not any("nominal nominal" in label for label in labels)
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
    table = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, offsets=offsets, min_ramp=2.5, curbs=False)
    f = table.frame
    law = StateFeedback(paper_gains().K, torque_max=60.0)
    bodies = [compose(nominal.replace(**{"user.offset": d})) for d in offsets]
    for (_, row), ramp in zip(f.iterrows(), largest_ramps(bodies, law)):
        assert row["max_ramp_up_deg"] == pytest.approx(math.degrees(ramp.up))
        assert row["max_ramp_deg"] == pytest.approx(min(math.degrees(ramp.up), math.degrees(ramp.down)))
    assert f["ramp_ok"].tolist() == (f["max_ramp_deg"] >= 2.5).tolist()
    assert not f["ramp_ok"].iloc[0] and f["ramp_ok"].iloc[1]  # −5 cm holds 2.3° both ways, 0 cm 3.4°
    assert list(f["ramp_up_by"]) == ["speed (controller)"] * 2
    assert (f["ok"] == f["torque_ok"] & f["ocp_feasible"] & f["margin_ok"] & f["stability_ok"] & f["ramp_ok"]).all()


def test_no_uphill_ramp_is_held_beyond_tipping_or_below_the_speed_band(nominal):
    """The nominal user with a 60 N·m motor, every offset of the default fitting grid: the steepest
    uphill ramp held never exceeds the chair's static rearward tipping angle (beyond it the centre of
    mass is behind the rear contact even with the casters down), and no run counted as held ends
    slower than the band (0.45 m/s of 0.5) or short of 2 m on the slope."""
    from wheeliekit.control.state_feedback import StateFeedback
    from wheeliekit.models.stability import static_stability
    from wheeliekit.robustness.ramps import largest_ramps

    offsets = np.round(np.linspace(-0.05, 0.15, 21), 6)
    params = [nominal.replace(**{"user.offset": float(d)}) for d in offsets]
    tips = [static_stability(p).rear_tip_rad for p in params]
    limits = largest_ramps([compose(p) for p in params], StateFeedback(paper_gains().K, torque_max=60.0),
                           rear_tips=tips)
    for d, tip, limit in zip(offsets, tips, limits):
        print(f"offset {d:+.2f} m: up {math.degrees(limit.up):5.2f}° ({limit.up_reason}, {limit.up_bound}), "
              f"rear tipping angle {math.degrees(tip):5.2f}°")
        assert limit.up <= tip
        held = limit.runs[limit.runs["held"]]
        assert (held["final_speed"] >= 0.45).all() and (held["final_speed"] <= 0.55).all()
        assert (held["climbed_m"] >= 2.0).all() and (held["rollback_m"] <= 0.05).all()


def test_a_stall_at_the_foot_is_not_held(nominal):
    """A light user far back (51 kg, +5 cm) with 60 N·m on a 0.38 rad ramp: the chair neither falls nor
    touches down — what 'held' used to mean — but rolls back 10 cm and stops at the foot."""
    from wheeliekit.control.state_feedback import StateFeedback
    from wheeliekit.robustness.wheelie_families import simulate_cases_batch

    body = compose(nominal.replace(**{"user.stature": 1.60, "user.mass": 51.2, "user.offset": 0.05}))
    law = StateFeedback(paper_gains().K, torque_max=60.0)
    old, _ = simulate_cases_batch([body], law, ramp_scenario(0.38, 0.5, body.R), HELD)
    run = ramp_runs(body, law, [0.38], 0.5).iloc[0]
    print(run.to_dict())
    assert old[0]["stable"] and old[0]["touchdowns"] == 0 and not np.isfinite(old[0]["fall_s"])
    assert not run["held"] and run["reason"] == "rollback"
    assert run["climbed_m"] < 0.1 and abs(run["final_speed"]) < 0.01 and run["rollback_m"] > 0.05


def test_the_how_tos_ramp_limits_with_and_without_the_speed_band(nominal):
    """The paper's gains within 60 N·m, step 0.005 rad: 0.06 rad (3.44°) each way, ended by the speed
    error (the law has no integral action); with the speed band opened, 0.145 rad (8.31°) uphill, ended
    by a touchdown, and 0.205 rad (11.75°) downhill, by a fall."""
    from wheeliekit.control.state_feedback import StateFeedback
    from wheeliekit.models.stability import static_stability
    from wheeliekit.robustness.ramps import RampDefinition

    body, tip = compose(nominal), static_stability(nominal).rear_tip_rad
    law = StateFeedback(paper_gains().K, torque_max=60.0)
    banded = largest_ramp(body, law, 0.5, step=0.005, rear_tip=tip)
    opened = largest_ramp(body, law, 0.5, step=0.005, rear_tip=tip, definition=RampDefinition(speed_band=10.0))
    for name, limit in (("±10 %", banded), ("opened", opened)):
        print(f"{name}: up {math.degrees(limit.up):.2f}° ({limit.up_reason}), down {math.degrees(limit.down):.2f}° "
              f"({limit.down_reason})")
    assert (banded.up, banded.down) == (pytest.approx(0.06), pytest.approx(0.06))
    assert (banded.up_reason, banded.down_reason, banded.up_bound) == ("speed", "speed", "controller")
    assert (opened.up, opened.down) == (pytest.approx(0.145), pytest.approx(0.205))
    assert (opened.up_reason, opened.down_reason) == ("touchdown", "fall") and opened.up < tip


def test_a_slow_chair_gets_the_time_to_climb_before_it_is_judged(nominal):
    """At 0.1 m/s the run stays on the slope 30 s, not 6: it covers the 2 m, so what ends it is the speed
    band (0.085 m/s of 0.1), never a 'stall' for want of time; at 0.5 m/s the run is the 6 s one."""
    from wheeliekit.control.state_feedback import StateFeedback
    from wheeliekit.robustness.ramps import judged_ramp

    body = compose(nominal)
    assert judged_ramp(0.02, 0.5, body.R).t_final == pytest.approx(ramp_scenario(0.02, 0.5, body.R).t_final)
    assert judged_ramp(0.02, 0.1, body.R).t_final == pytest.approx(5.0 + 2.0 / 0.1 + 30.0)
    runs = ramp_runs(body, StateFeedback(paper_gains().K, torque_max=60.0), [0.02], 0.1)
    print(runs.iloc[0].to_dict())
    assert runs["climbed_m"].iloc[0] > 2.0 and runs["reason"].iloc[0] == "speed"


# the how-to's two tables ("Slopes and ramps"): [up, down] in degrees per gains and motor (None: ideal),
# with the speed band and with it opened; None marks a search that held to its end (0.4 rad, 22.92°)
BANDED = {"paper": 3.44, "tuned": 4.58, "lqr": 0.57}
OPENED = {("paper", None): (8.31, None), ("paper", 100.0): (8.31, 19.48), ("paper", 60.0): (8.31, 11.75),
          ("tuned", None): (8.31, None), ("tuned", 100.0): (8.31, 19.48), ("tuned", 60.0): (8.02, 11.46),
          ("lqr", None): (2.86, None), ("lqr", 100.0): (2.86, 21.20), ("lqr", 60.0): (3.15, 12.32)}


def test_the_how_tos_ramp_tables(nominal):
    from wheeliekit.models.stability import static_stability
    from wheeliekit.robustness.ramps import RampDefinition
    from wheeliekit.robustness.wheelie_families import wheelie_controller

    body, tip = compose(nominal), static_stability(nominal).rear_tip_rad
    opened = RampDefinition(speed_band=10.0)
    for (gains, motor), (up, down) in OPENED.items():
        law = wheelie_controller(gains, body, motor)
        banded = largest_ramp(body, law, 0.5, step=0.005, rear_tip=tip)
        wide = largest_ramp(body, law, 0.5, step=0.005, rear_tip=tip, definition=opened)
        ours = [round(math.degrees(v), 2) for v in (banded.up, banded.down, wide.up, wide.down)]
        print(f"{gains}, {motor} N·m: published (how-to) {BANDED[gains]}, {BANDED[gains]}, {up}, {down}; ours {ours}")
        assert ours[:2] == [BANDED[gains]] * 2 and (banded.up_reason, banded.up_bound) == ("speed", "controller")
        assert ours[2] == pytest.approx(up, abs=0.01)
        if down is None:
            assert wide.censored_down and ours[3] == pytest.approx(22.92, abs=0.01)
        else:
            assert ours[3] == pytest.approx(down, abs=0.01) and wide.down_reason == "fall"


def test_the_fitting_table_searches_the_ramps_only_when_asked(nominal):
    """Without ``ramps`` or a required ramp the ramp columns are empty (NaN, "") and no ramp_ok is judged;
    with ``ramps`` alone they are the same numbers as with a required ramp, and no criterion is added."""
    from wheeliekit.robustness.fitting import fitting_table

    plain = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, offsets=[0.0]).frame
    searched = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, offsets=[0.0], ramps=True).frame
    required = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, offsets=[0.0], min_ramp=2.5).frame
    ramp_columns = ["max_ramp_up_deg", "max_ramp_down_deg", "max_ramp_deg"]
    assert plain[ramp_columns].isna().all().all() and (plain[["ramp_up_by", "ramp_down_by"]] == "").all().all()
    assert "ramp_ok" not in plain and "ramp_ok" not in searched
    assert searched[ramp_columns].to_numpy().tolist() == required[ramp_columns].to_numpy().tolist()
    assert searched["max_ramp_deg"].iloc[0] > 3.0  # 3.4° both ways at 0 m
