"""Saturation-aware regions of attraction (invariant ellipsoids under ±24 V / the wheelie's torque)."""

import numpy as np
import pytest

from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.robustness.balance_limits import BalanceCriterion, batch_inputs, limit_rows
from wheeliekit.robustness.balance_regions import nonlinear_region, region_of_attraction
from wheeliekit.sim.batch import simulate_batch

BASE = plant_params("derived-fit")
QUIET = BASE.model_copy(update={"f_R": 0.0})  # the linear model has no rolling resistance (§4.8)


def saturated_linear_run(loop, x0, t_end=15.0, dt=1e-3):
    """ẋ = A x + B sat(G x) + E (G x − sat G x), RK4 in NumPy: the system the ellipsoid certifies."""
    def f(x):
        u = loop.G @ x
        us = np.clip(u, -24.0, 24.0)
        return loop.A @ x + loop.B @ us + loop.E @ (u - us)
    x = np.array(x0, float)
    for _ in range(int(t_end / dt)):
        k1 = f(x); k2 = f(x + dt / 2 * k1); k3 = f(x + dt / 2 * k2); k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@pytest.mark.parametrize("name,mode", [("lqr", "indoor"), ("robust", "joystick")])
def test_region_is_verified_and_invariant(name, mode):
    controller = design_balance(name, mode, "derived-fit")
    cert = region_of_attraction(controller, BASE)
    assert cert.certified and cert.verify()
    print(f"{name} {mode}: certified initial tilt {cert.reach:.4f} rad ({np.rad2deg(cert.reach):.1f}°)")
    # points on the ellipsoid's boundary, the tilt direction among them, all return to the origin
    rng = np.random.default_rng(1)
    L = np.linalg.cholesky(np.linalg.inv(cert.P))
    starts = [cert.reach * 0.999 * cert.direction] + [L @ (d / np.linalg.norm(d)) for d in rng.normal(size=(4, len(cert.P)))]
    for x0 in starts:
        assert np.linalg.norm(saturated_linear_run(cert.loops[0], x0)) < 1e-2 * np.linalg.norm(x0)


def test_linearised_region_against_the_simulated_limit():
    """Indoor: the motors set the limit, and the linearised certificate lands within 2 % of the
    nonlinear simulation without rolling resistance (which the linear model leaves out)."""
    lqr = design_balance("lqr", "indoor", "derived-fit")
    row = limit_rows("6.2", lqr, "indoor", QUIET, cells={("1", "chassis_longitudinal_lean")}, certify=False)[0]
    reach = region_of_attraction(lqr, BASE).reach
    print(f"Indoor LQR: simulated (f_R = 0) {row['limit']:.4f} rad, linearised certificate {reach:.4f} rad")
    assert reach == pytest.approx(row["limit"], rel=0.02)


def test_nonlinear_region_is_below_the_simulated_limit_and_holds_in_simulation():
    """Beside Tables 6.2 / 6.3 (condition 1): the certified tilt of the nonlinear chair, per controller,
    never above the simulated limit (with rolling resistance, as the tables run), and the chair
    tilted by it recovers."""
    for mode, table in (("indoor", "6.2"), ("joystick", "6.3")):
        for name in ("pi", "lqr", "robust", "scheduled"):
            controller = design_balance(name, mode, "derived-fit")
            row = limit_rows(table, controller, mode, BASE, cells={("1", "chassis_longitudinal_lean")})[0]
            print(f"{mode} {name}: simulated {row['limit']:.4f} rad, certified {row['certified']:.4f} rad "
                  f"({row['certified_by']})")
            assert 0.25 * row["limit"] < row["certified"] < row["limit"]
            for params in (QUIET, BASE):
                res = simulate_batch(controller, *batch_inputs(params, mode, [{"theta3_0": row["certified"]}]), 10.0)
                assert BalanceCriterion().judge(res)[0].all()
    cert = nonlinear_region(design_balance("lqr", "indoor", "derived-fit"), BASE)
    assert cert.verify()


def test_region_over_a_user_box_is_smaller_and_refused_where_it_cannot_exist():
    lqr = design_balance("lqr", "joystick", "derived-fit")
    nominal, box = region_of_attraction(lqr, BASE), region_of_attraction(lqr, BASE, {"m4": (60.0, 120.0)})
    assert box.verify() and box.reach < nominal.reach
    freerun = region_of_attraction(design_balance("lqr", "freerun", "derived-fit"), BASE)
    assert not freerun.certified and "line of equilibria" in freerun.status
    smc = region_of_attraction(design_balance("smc", "indoor", "derived-fit"), BASE)
    assert not smc.certified and smc.status.startswith("not covered")
