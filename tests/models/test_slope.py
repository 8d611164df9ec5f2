"""The ground's slope α in the seed-000 models: level ground gives the recorded numbers exactly, and on
a slope the equations agree with an independent derivation, conserve energy, hold the chair still
where ``slope_balance`` says, and lift the casters at the quasi-static torque."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wheeliekit.models import compose
from wheeliekit.models.trunk import compose_trunk, trunk_balance
from wheeliekit.models.wheelie import (four_wheel_holding_torque, front_normal_force, liftoff, phase1, phase2,
                                       phase2_energy, slope_balance)

LEVEL = json.loads((Path(__file__).parent / "data" / "level_ground_reference.json").read_text())
SLOPES = (-0.3, -0.0831, 0.0831, 0.25)  # rad; ±0.0831 is a 1:12 ramp
RNG = np.random.default_rng(24)


def _body(nominal, slope, **chair):
    changes = {"slope": slope, **{f"chair.{k}": v for k, v in chair.items()}}
    return compose(nominal.replace(**changes))


def test_level_ground_gives_the_recorded_numbers_bit_for_bit(nominal):
    """tests/models/data/level_ground_reference.json was recorded (repr of each float) by the code
    before the slope entered the models: the closed-form lift-off torque must come out identical, not
    merely close; the two lift-off OCPs to 1e-12 (their NLPs have since been assembled block by block,
    ocp/staged.py: the same derivatives summed in another order); six family cases on both engines to
    1e-10 relative, every flag and count exactly. The simulated values sit on SciPy's DOP853 and on
    compiled kernels, whose last digits move with upstream releases (by at most 8e-12 relative with
    the releases of December 2026); a slope term left on level ground would move them by far more."""
    from wheeliekit.control.wheelie import paper_gains
    from wheeliekit.models.liftoff_torque import liftoff_torque
    from wheeliekit.ocp.liftoff import LiftoffProblem
    from wheeliekit.ocp.trunk_liftoff import solve_trunk_liftoff
    from wheeliekit.robustness.wheelie_families import family_cases, run_cases
    from wheeliekit.sim.scenario import seed000_scenario

    assert nominal.slope == 0.0
    lt = liftoff_torque(nominal)
    r = LiftoffProblem().solve(nominal)
    tr = solve_trunk_liftoff(nominal, options={"nodes": 30, "nodes_phase1": 10})
    ours = {"tau_liftoff": lt.tau_liftoff, "accel_liftoff": lt.accel_liftoff, "J": r.J,
            "peak_torque": r.peak_torque, "t_final": r.t_final, "trunk_J": tr.J, "trunk_t_final": tr.t_final}
    for key, value in ours.items():
        print(f"{key}: recorded {LEVEL[key]}, ours {value!r}")
        if key in ("tau_liftoff", "accel_liftoff"):
            assert repr(value) == LEVEL[key]
        else:
            assert value == pytest.approx(float(LEVEL[key]), rel=1e-12, abs=1e-12), key
    assert abs(r.J / 964.3 - 1) < 5e-5  # the paper's J = 964.3 N²·s
    cases = family_cases(nominal, "all")[:6]
    for engine in ("batch", "exact"):
        summary = run_cases(cases, paper_gains(), seed000_scenario(), engine=engine).summary
        for column, values in LEVEL[f"family_{engine}"].items():
            for value, recorded in zip(summary[column], values, strict=True):
                if isinstance(value, (float, np.floating)) and not isinstance(value, bool):
                    assert value == pytest.approx(float(recorded), rel=1e-10, abs=1e-14, nan_ok=True), (engine, column)
                else:
                    assert repr(value) == recorded, (engine, column)


def _world_frame_accelerations(b, x, tau):
    """(φ̈, θ̈) from Lagrange's equations written with φ_w from the true vertical: the axle runs along
    the slope, (R·θ·cos α, R·θ·sin α); the upper body's centre of mass is l·(sin φ_w, cos φ_w) from it.
    T = ½·M11·θ̇² + Mc·R·l·cos(φ_w + α)·θ̇·φ̇ + ½·M22·φ̇², V = (Mc + Mr)·g·R·θ·sin α + Mc·g·l·cos φ_w;
    the rolling resistance on the static normal force (Mc + Mr)·g·cos α, as eq 43."""
    a = b.slope
    phi_w, dphi, dtheta = x[0] - a, x[1], x[3]  # the chair-frame φ is φ_w + α
    m11, m22 = b.JR + (b.Mr + b.Mc) * b.R ** 2, b.Jc + b.Mc * b.l ** 2
    m12 = b.Mc * b.R * b.l * np.cos(phi_w + a)
    rolling = b.f_w * (b.Mc + b.Mr) * b.g * np.cos(a) * np.tanh(dtheta / 1e-2)
    rhs = [tau - rolling * b.R - (b.Mc + b.Mr) * b.g * b.R * np.sin(a)
           + b.Mc * b.R * b.l * np.sin(phi_w + a) * dphi ** 2,
           -tau + b.Mc * b.g * b.l * np.sin(phi_w)]
    theta_dd, phi_dd = np.linalg.solve([[m11, m12], [m12, m22]], rhs)
    return phi_dd, theta_dd


@pytest.mark.parametrize("slope", SLOPES)
def test_phase2_on_a_slope_is_lagranges_equations_in_the_world_frame(nominal, slope):
    b = _body(nominal, slope, rolling_resistance=0.015)
    for _ in range(8):
        x = RNG.uniform([-0.4, -2, -5, -3], [0.4, 2, 5, 3])
        tau = RNG.uniform(-60, 60)
        xdot = np.asarray(phase2()(x, tau, b.to_vector(), [0, 0])).ravel()
        phi_dd, theta_dd = _world_frame_accelerations(b, x, tau)
        assert xdot[[1, 3]] == pytest.approx([phi_dd, theta_dd], rel=1e-11, abs=1e-11)


@pytest.mark.parametrize("slope", SLOPES)
def test_unforced_phase2_on_a_slope_conserves_energy(nominal, slope):
    """τ = F = f_w = 0: E = T + V (with the climb along the slope) drifts < 1e-9 over 2 s, while
    the chair rolls and the body swings."""
    b = _body(nominal, slope)
    p = b.to_vector()
    sol = solve_ivp(lambda t, x: np.asarray(phase2()(x, 0.0, p, [0, 0])).ravel(), (0, 2.0), [0.2, 0.0, 0.0, 1.0],
                    method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    energies = [float(phase2_energy()(sol.sol(t), p)) for t in np.linspace(0, 2.0, 41)]
    assert sol.success and np.ptp(energies) < 1e-9 * max(1.0, abs(energies[0]))
    assert np.ptp(sol.y[2]) > 0.1


@pytest.mark.parametrize("slope", SLOPES)
def test_the_balance_on_a_slope_holds_the_chair_still(nominal, slope):
    b = _body(nominal, slope, rolling_resistance=0.015)
    phi, tau = slope_balance(b)
    xdot = np.asarray(phase2()([phi, 0, 0, 0], tau, b.to_vector(), [0, 0])).ravel()
    assert xdot == pytest.approx([0, 0, 0, 0], abs=1e-12)
    assert np.sign(phi - slope) == np.sign(slope) and np.sign(tau) == np.sign(slope)  # leans into the slope
    hold = four_wheel_holding_torque(b)
    assert float(phase1()([0, 0], hold, b.to_vector(), [0, 0])[1]) == pytest.approx(0.0, abs=1e-12)
    # the trunk model's balance residual vanishes at the same angle with the trunk at ψ = 0
    trunk = compose_trunk(nominal.replace(slope=slope))
    assert float(trunk_balance()(phi, 0.0, trunk.to_vector())) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("slope", SLOPES)
def test_the_quasi_static_liftoff_torque_unloads_the_casters(nominal, slope):
    """With massless rear wheels (Mr = JR = 0, no caster spin) eqs 42/62 on the slope and the full
    phase-1 normal force must agree: the quasi-static torque leaves N_f = 0 exactly; 1 N·m less
    keeps the casters down."""
    b = replace(_body(nominal, slope), Mr=0.0, JR=0.0, caster_term=0.0)
    b = replace(b, M_total=b.Mc)
    p = b.to_vector()
    _, tau_nf = (float(v) for v in liftoff()(p, b.dx_cg, b.h_cg))
    n_f = float(front_normal_force()([0, 0], tau_nf, p, [0, 0], b.phi0, b.wheelbase))
    assert n_f == pytest.approx(0.0, abs=1e-9)
    assert float(front_normal_force()([0, 0], tau_nf - 1.0, p, [0, 0], b.phi0, b.wheelbase)) > 0


def test_the_traction_that_lifts_is_the_same_up_and_down_a_slope(nominal):
    """What unloads the casters is the ground's traction F = M·g·cos α·dx/h (moments about the centre
    of mass), the same up and down; the motor's torque differs only by the wheels' spin inertia
    times the acceleration, which is smaller uphill: τ_nf(+α) < τ_nf(0) < τ_nf(−α) for small α."""
    taus = {}
    for a in (-0.1, 0.0, 0.1):
        b = _body(nominal, a)
        accel, tau = (float(v) for v in liftoff()(b.to_vector(), b.dx_cg, b.h_cg))
        spin = (b.JR / b.R ** 2 + b.caster_term) * accel * b.R  # torque that spins the wheels up
        traction = (tau - spin) / b.R
        assert traction == pytest.approx(b.M_total * b.g * np.cos(a) * b.dx_cg / b.h_cg, rel=1e-12)
        taus[a] = tau
    assert taus[0.1] < taus[0.0] < taus[-0.1]
