"""Success rates over random users against the exact simulator's verdicts."""

import pytest

from wheeliekit.control.state_feedback import StateFeedback
from wheeliekit.control.wheelie import PAPER_K
from wheeliekit.models import compose
from wheeliekit.params import preset
from wheeliekit.robustness.population import draw_users, success_rates
from wheeliekit.robustness.wheelie_families import StabilityCriterion, judge
from wheeliekit.sim.hybrid import simulate_wheelie
from wheeliekit.sim.scenario import seed000_scenario

BOX = {"user.mass": (60.0, 90.0), "user.stature": (1.6, 1.9), "user.offset": (-0.05, 0.10)}


def test_users_stay_in_the_widened_box_and_the_allowed_ranges():
    inside = draw_users(BOX, 2000, seed=1)
    assert inside["user.mass"].between(60, 90).all() and inside["user.offset"].between(-0.05, 0.10).all()
    wide = draw_users(BOX, 2000, seed=1, widen=3.0)  # mass 30–120, stature 1.3 → clipped at 1.40 m
    assert wide["user.mass"].min() < 40 and wide["user.stature"].min() >= 1.40
    assert wide["user.offset"].between(-0.30, 0.30).all() and wide["user.offset"].max() > 0.2


def test_success_counts_are_the_exact_simulators_verdicts():
    """Six users of the box widened ×3 (some fail), the paper's K saturated at 120 N·m: the batch
    success count equals the count of sim.hybrid runs judged by the same rule."""
    n, widen, tmax = 6, 3.0, 120.0
    run = success_rates({"paper": PAPER_K}, BOX, n=n, widen=(widen,), seed=4, torque_max=tmax)
    users = draw_users(BOX, n, seed=4, widen=widen)
    law, sc = StateFeedback(PAPER_K, torque_max=tmax), seed000_scenario()
    exact = [judge(simulate_wheelie(compose(preset().replace(**row)), law, sc), sc, StabilityCriterion())[0]
             for row in users.to_dict(orient="records")]
    row = run.frame.iloc[0]
    assert row["success"] == sum(exact), (row["reasons"], exact)
    assert row["success_rate"] == pytest.approx(100.0 * sum(exact) / n)
