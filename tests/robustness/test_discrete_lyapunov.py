"""Discrete certificates of sampled laws (robustness.discrete_lyapunov): AᵢᵀPAᵢ − ρ²P ≼ 0."""

import numpy as np
import pytest

from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.robustness.discrete_lyapunov import (SAMPLED_LOCAL, certify_box_discrete,
                                                     sampled_closed_loop, sampled_cell)

BOX = {"m4": (60.0, 120.0), "l4": (0.30, 0.40)}


def test_the_sampled_loop_is_the_simulated_one_near_upright():
    """A^k·x̂0 of the linear sampled loop against the nonlinear discrete simulator from 1 mrad."""
    from wheeliekit.sim.balance import BalanceOptions, simulate_balance
    from wheeliekit.sim.balance_scenarios import BalanceScenario
    params = plant_params("derived").model_copy(update={"f_R": 0.0})
    law = design_balance("dsmc", "joystick", "derived")
    A = sampled_closed_loop(law, params)
    x0 = np.zeros(A.shape[0])
    x0[3] = 1e-3
    run = simulate_balance(params, law, BalanceScenario("tiny", 1.02, x0=(0.0, 0.0, 0.0, 1e-3)),
                           BalanceOptions(sample_dt=0.02))
    linear = np.linalg.matrix_power(A, 50) @ x0
    sim = run.frame[["v", "omega", "dtheta3", "theta3"]].iloc[-1].to_numpy()
    err = np.max(np.abs(linear[:4] - sim)) / np.max(np.abs(sim))
    print(f"after 50 periods: linear {linear[:4]}, nonlinear {sim}, relative difference {err:.1e}")
    assert err < 1e-2


@pytest.mark.parametrize("controller, mode", [("lqr", "joystick"), ("dsmc", "indoor"), ("pi", "freerun")])
def test_certified_sampled_loops_decay_at_the_certified_radius(controller, mode):
    base = plant_params("derived")
    law = design_balance(controller, mode, "derived", 0.02)
    cert = certify_box_discrete(law, base, BOX, points=3, iterations=5)
    print(controller, mode, cert.to_dict())
    assert cert.certified and cert.verify()
    assert cert.worst_grid_radius <= cert.radius < 1.0
    assert cert.alpha == pytest.approx(-np.log(cert.radius) / 0.02)
    assert cert.shared_equilibria == (1 if mode == "freerun" else 0)  # free rolling
    # independent of the LMIs: V(x) = xᵀPx shrinks by ρ² a period along every certified system
    rng = np.random.default_rng(0)
    for A in cert.systems:
        x = rng.normal(size=A.shape[0])
        for _ in range(20):
            nxt = A @ x
            assert nxt @ cert.P @ nxt <= cert.radius ** 2 * (x @ cert.P @ x) * (1 + 1e-9)
            x = nxt


def test_the_sampled_sliding_mode_is_refused_with_its_unstable_point():
    """The continuous design's boundary layer sampled at 50 Hz: no certificate (|λ| > 1)."""
    cert = certify_box_discrete(design_balance("smc", "joystick", "derived", 0.02), plant_params("derived"),
                                BOX, points=3, iterations=2)
    print(cert.to_dict())
    assert not cert.certified and cert.destabilising_point is not None and cert.worst_grid_radius > 1.0


def test_table_cells_of_sampled_laws_are_certified_or_say_why():
    base = plant_params("derived-fit")
    law = design_balance("dsmc", "joystick", "derived-fit")
    value, how = sampled_cell("6.4", law, base, "l3", "3", "l3", (0.2, 3.0), 0.01 * base.l3)
    print(value, how)
    assert value > base.l3 and how == SAMPLED_LOCAL
    value, how = sampled_cell("6.3", law, base, "chassis_longitudinal_lean", "1", "theta3_0", (0.0, 0.49), 1.0)
    assert np.isnan(value) and how.startswith("not covered")
