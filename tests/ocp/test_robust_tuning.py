"""One K over a box of users: the S-scenario gain-tuning NLP, its regret and the CLI."""

import json

import numpy as np
import pytest
from conftest import page_figures, visible_text

from wheeliekit.cli import main
from wheeliekit.control.wheelie import PAPER_K
from wheeliekit.models import compose
from wheeliekit.ocp.gain_tuning import GainTuningProblem, TuningOptions
from wheeliekit.ocp.robust_tuning import RobustTuningProblem, robust_tune, scenario_params, scenario_points
from wheeliekit.params import preset

BOX = {"user.mass": (60.0, 90.0), "user.stature": (1.6, 1.9), "user.offset": (-0.05, 0.10)}
OPTS = TuningOptions(nodes=30)


@pytest.fixture(scope="module")
def both():
    return {obj: robust_tune(BOX, 8, obj, OPTS) for obj in ("mean", "worst")}


def test_scenarios_are_the_grid_when_s_is_a_power_else_a_latin_hypercube_sample():
    grid = scenario_points(BOX, 8)
    assert len(grid) == 8 and len(grid.drop_duplicates()) == 8
    assert set(grid["user.mass"]) == {60.0, 90.0} and set(grid["user.offset"]) == {-0.05, 0.10}
    sob = scenario_points(BOX, 10, seed=3)
    assert len(sob) == 10 and sob["user.mass"].between(60, 90).all() and sob["user.mass"].nunique() == 10


def test_robust_k_solves_and_no_user_does_better_with_it_than_with_its_own(both):
    for obj, r in both.items():
        f = r.to_frame()
        assert r.success, obj
        assert f["own_success"].all()
        # the own optimum is the best a single K can do for that user: regret ≥ 0 (−0.5 % for IPOPT's
        # local optima and tolerance)
        assert (f["regret_pct"] > -0.5).all(), f["regret_pct"].tolist()
        assert r.regret_max == pytest.approx(f["regret_pct"].max())
        assert r.J_worst == pytest.approx(f["J_robust"].max()) and r.J_mean == pytest.approx(f["J_robust"].mean())
    # each objective wins on its own measure (0.1 % slack)
    assert both["worst"].J_worst <= both["mean"].J_worst * 1.001
    assert both["mean"].J_mean <= both["worst"].J_mean * 1.001


def test_robust_k_meets_every_users_constraints_in_an_accurate_simulation(both):
    """The collocated trajectories are checked against simulate_phase2 (DOP853): φ ≤ φ0 and settled
    (1e-3 relative slack on the settling neighbourhood), and the collocated J within 8 % (the mesh error of N = 30; 5.5 % measured on the lightest user) of J on the
    simulated states."""
    problem = GainTuningProblem(OPTS)
    checker = RobustTuningProblem.__new__(RobustTuningProblem)
    checker.options = OPTS
    for r in both.values():
        for q, J in zip(scenario_params(preset(), scenario_points(BOX, 8)), r.to_frame()["J_robust"]):
            body = compose(q)
            assert checker._settled(body, problem._states(body, r.K))
            assert problem.closed_loop_cost(body, r.K) == pytest.approx(J, rel=0.08)


def test_one_scenario_is_the_single_user_tuning():
    q = scenario_params(preset(), scenario_points({"user.mass": (75.0, 75.0 + 1e-9)}, 1))
    frame, K, outcome = RobustTuningProblem(1, "mean", OPTS).solve(q, own=False)
    single = GainTuningProblem(OPTS).solve(compose(q[0]), K0=PAPER_K, J_open=float("nan"))
    assert outcome.success and single.success
    np.testing.assert_allclose(K, single.K, rtol=1e-4)
    assert frame["J_robust"][0] == pytest.approx(single.J, rel=1e-6)


def run(capsys, *args):
    code = main(list(args))
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_tune_users_json_fields_and_the_regret_page(capsys, tmp_path):
    code, out, _ = run(capsys, "tune", "--users", "user.mass=60:90", "--users", "user.offset=-0.05:0.1",
                       "--scenarios", "4", "--objective", "worst", "--nodes", "30", "--population", "20",
                       "--sensor", "--out", str(tmp_path / "page"), "--json")
    payload = json.loads(out)
    assert code == 0 and payload["success"] and payload["S"] == 4 and payload["objective"] == "worst"
    assert {"J_mean", "J_worst", "regret_max", "J_worst_paper", "J_mean_paper", "K"} <= payload.keys()
    assert payload["J_worst"] >= payload["J_mean"] and len(payload["scenarios"]) == 4
    rows = payload["population"]["rows"]
    assert len(rows) == 9 and {r["law"] for r in rows} == {"paper", "tuned", "robust"}
    assert all(r["users"] == 20 and 0 <= r["success"] <= 20 for r in rows)
    assert set(payload["sensor"]["tolerated_offset"]) == {"paper", "tuned", "robust"}
    assert len(payload["sensor"]["runs"]) == 3 * 12 * 3
    html = (tmp_path / "page" / "robust_tuning.html").read_text(encoding="utf-8")
    assert any(trace["type"] == "heatmap" for figure in page_figures(html) for trace in figure["data"])
    assert "Regret [%]" in visible_text(html) and "φ-sensor offset runs" in visible_text(html)
    assert len((tmp_path / "page" / "scenarios.csv").read_text().splitlines()) == 1 + 4


@pytest.mark.parametrize("args, message", [
    (["--users", "user.mass=90:60"], "LOW must be below HIGH"),
    (["--users", "user.mass"], "--users 'user.mass' is not allowed"),
    (["--users", "user.mass=10:90"], "user.mass"),
    (["--users", "user.weight=60:90"], "weight"),
    (["--users", "user.mass=60:90", "--objective", "median"], "--objective 'median'"),
    (["--users", "user.mass=60:90", "--scenarios", "0"], "--scenarios = 0"),
    (["--users", "user.mass=60:90", "--population", "-1"], "--population = -1"),
    (["--population", "10"], "need --users"),
    (["--out", "/tmp/never-written-robust"], "need --users"),
])
def test_tune_users_bad_input_exits_2_with_one_line(capsys, args, message):
    code, out, err = run(capsys, "tune", *args)
    assert code == 2 and out == "" and message in err and err.count("\n") == 1, err


@pytest.mark.parametrize("objective, torque_max", [("mean", None), ("worst", None), ("mean", 150.0), ("worst", 150.0)])
def test_assembled_derivatives_equal_casadis_own_of_the_whole_nlp(objective, torque_max):
    """The gradient, Jacobian and Hessian built scenario by scenario equal CasADi's AD of the whole
    mapped NLP at a random point (random multipliers)."""
    import casadi as ca

    opts = TuningOptions(nodes=10, horizon=1.0, settle_time=0.8, torque_max=torque_max)
    problem = RobustTuningProblem(3, objective, opts)
    nlp = problem._nlp
    x, p = nlp["x"], nlp["p"]
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nlp["g"].numel())
    lagrangian = lam_f * nlp["f"] + ca.dot(lam_g, nlp["g"])
    own = {"nlp_grad_f": ca.Function("gf", [x, p], [nlp["f"], ca.gradient(nlp["f"], x)]),
           "nlp_jac_g": ca.Function("jg", [x, p], [nlp["g"], ca.jacobian(nlp["g"], x)]),
           "nlp_hess_l": ca.Function("hl", [x, p, lam_f, lam_g], [ca.triu(ca.hessian(lagrangian, x)[0])])}
    rng = np.random.default_rng(1)
    bodies = [compose(q) for q in scenario_params(preset(), scenario_points({"user.mass": (60.0, 90.0)}, 3))]
    point = [rng.normal(size=x.numel()), np.concatenate([b.to_vector() for b in bodies]), 0.7,
             rng.normal(size=lam_g.numel())]
    for name, reference in own.items():
        args = point[:reference.n_in()]
        ours, theirs = problem._solver.get_function(name).call(args), reference.call(args)
        for a, b in zip(ours, theirs):
            np.testing.assert_allclose(np.asarray(ca.densify(a)), np.asarray(ca.densify(b)), rtol=1e-10, atol=1e-10)
