"""The trunk model (models/trunk.py): Lagrange's M(q) and energy, and, with the trunk held, today's
one-body model (eqs 34/38, 19, 42/62) to 1e-12."""

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wheeliekit.models import compose
from wheeliekit.models.trunk import (TRUNK_PARAM_NAMES, _positions, compose_trunk, trunk_com,
                                     trunk_lagrangian, trunk_phase1, trunk_phase2)
from wheeliekit.models.wheelie import front_normal_force, phase1, phase2
from wheeliekit.params.trunk import TrunkParams
from wheeliekit.models.liftoff_torque import liftoff_torque_of

RNG = np.random.default_rng(16)


@pytest.fixture(scope="module", params=[(0.0, 0.0), (0.06, 0.0), (0.06, 0.12), (0.0, -0.3)],
                ids=["offset0", "offset6cm", "offset6cm-uphill", "offset0-downhill"])
def params(request, nominal):
    offset, slope = request.param
    return nominal.replace(**{"user.offset": offset, "chair.rolling_resistance": 0.01, "slope": slope,
                              "chair.frontal_area": 0.5, "chair.caster_inertia": 0.01})


def _M(body, q):
    return np.asarray(trunk_lagrangian()(q, [0, 0, 0], body.to_vector())[0])


def test_mass_matrix_symmetric_positive_definite(params):
    body = compose_trunk(params)
    for _ in range(20):
        q = RNG.uniform([-10, -1.2, -1.2], [10, 1.2, 1.5])
        M = _M(body, q)
        assert np.allclose(M, M.T, rtol=0, atol=1e-14)
        assert np.linalg.eigvalsh(M).min() > 0


def test_kinetic_energy_matches_the_positions_of_the_bodies(params):
    """T built from v = v_axle + ω × r equals ½Σ m|ṗ|² + ½Σ J ω² from the bodies' positions."""
    body = compose_trunk(params)
    p = ca.DM(body.to_vector())
    P = {n: p[i] for i, n in enumerate(TRUNK_PARAM_NAMES)}
    q, qd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3)
    base, hat = _positions(P, q)
    vb, vh = ca.jtimes(base, q, qd), ca.jtimes(hat, q, qd)
    T_pos = (0.5 * (body.rigid.Mr * body.rigid.R ** 2 + body.rigid.JR) * qd[0] ** 2
             + 0.5 * body.Mb * ca.dot(vb, vb) + 0.5 * body.Jb * qd[1] ** 2
             + 0.5 * body.mh * ca.dot(vh, vh) + 0.5 * body.Jh * (qd[1] + qd[2]) ** 2)
    T_pos = ca.Function("T", [q, qd], [T_pos])
    for _ in range(10):
        qv, qdv = RNG.uniform(-1, 1, 3), RNG.uniform(-2, 2, 3)
        T = 0.5 * qdv @ _M(body, qv) @ qdv
        assert T == pytest.approx(float(T_pos(qv, qdv)), rel=1e-12)


@pytest.mark.parametrize("slope", [0.0, 0.15])
def test_unforced_energy_is_conserved(nominal, slope):
    """τ = τ_h = 0, no resistance, no backrest: E = T + V drifts < 1e-9 over 2 s, on level ground
    and on a slope (V then includes the climb along it)."""
    body = replace(compose_trunk(nominal.replace(slope=slope)), k_b=0.0, c_b=0.0)
    p = body.to_vector()
    f = trunk_phase2()
    energy = trunk_lagrangian()

    def E(x):
        return float(energy([x[2], x[0], x[4]], [x[3], x[1], x[5]], p)[2])

    x0 = [0.1, 0.0, 0.0, 0.3, 0.2, -0.5]
    sol = solve_ivp(lambda t, x: np.asarray(f(x, [0, 0], p, [0, 0])[0]).ravel(), (0, 2.0), x0,
                    method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    energies = [E(sol.sol(t)) for t in np.linspace(0, 2.0, 41)]
    assert sol.success and np.ptp(energies) < 1e-9 * max(1.0, abs(energies[0]))
    assert np.ptp(sol.y[4]) > 0.1  # the trunk did move


def test_trunk_held_is_todays_body_to_1e12(params):
    """Mc, Jc, l read off M(q) at ψ = 0 (eqs 34/38) and φ0 equal compose(params) — the calibrated
    upper body, whichever way its extra inertia is shared."""
    rigid = compose(params)
    for share in (0.0, 0.4, 1.0):
        body = compose_trunk(params, TrunkParams(hat_inertia_share=share))
        phi = 0.13
        M = _M(body, [0.0, phi, 0.0])
        Mc = (M[0, 0] - rigid.JR) / rigid.R ** 2 - rigid.Mr
        l = M[0, 1] / (Mc * rigid.R * np.cos(phi))
        Jc = M[1, 1] - Mc * l ** 2
        for ours, theirs in ((Mc, rigid.Mc), (Jc, rigid.Jc), (l, rigid.l)):
            assert ours == pytest.approx(theirs, rel=1e-12, abs=0)
        held = body.rigid_at(0.0)
        for name in ("Mc", "Jc", "l", "phi0", "dx_cg", "h_cg", "M_total"):
            assert getattr(held, name) == pytest.approx(getattr(rigid, name), rel=1e-12, abs=1e-15)
        assert float(trunk_com()(0.0, 0.0, body.to_vector())[0]) == pytest.approx(0.0, abs=1e-15)


def test_extra_inertia_share(nominal):
    """Share 0: the HAT keeps Winter's own inertia m(0.496·L)² and the frame takes the calibrated
    extra; share 1: the other way round."""
    winter = compose_trunk(nominal.replace(**{"reading.jc_scale": 1.0}))
    zero, one = compose_trunk(nominal), compose_trunk(nominal, TrunkParams(hat_inertia_share=1.0))
    assert zero.Jh == pytest.approx(zero.mh * (0.496 * zero.hat_length) ** 2, rel=1e-12)
    assert winter.extra_inertia == pytest.approx(0.0, abs=1e-12)
    assert zero.extra_inertia == pytest.approx(compose(nominal).Jc * (1 - 1 / 1.2706), rel=1e-9)
    assert one.Jh - zero.Jh == pytest.approx(zero.extra_inertia, rel=1e-12)
    assert zero.mh == pytest.approx(0.678 * 75) and zero.ch == pytest.approx(0.626 * zero.hat_length)


def test_locked_phases_equal_todays_equations(params):
    """ψ held: phase 2 is eqs 34/38, phase 1 is eq 19 and N_f is the one-body front normal force,
    with rolling resistance, drag, caster inertia and a push w = (F, d)."""
    body = compose_trunk(params)
    rigid, p, pr = body.rigid, body.to_vector(), body.rigid.to_vector()
    for _ in range(10):
        x = RNG.uniform(-1, 1, 4)
        tau, w = RNG.uniform(-80, 80), RNG.uniform([-20, 0], [20, 1.5])
        ours = np.asarray(trunk_phase2(True)([*x, 0, 0], [tau, 0], p, w)[0]).ravel()
        assert ours[:4] == pytest.approx(np.asarray(phase2()(x, tau, pr, w)).ravel(), rel=1e-12, abs=1e-12)
        assert ours[4:] == pytest.approx([0, 0], abs=0)
        xdot, _, _, n_f = trunk_phase1(True)([x[0], x[1], 0, 0], [tau, 0], p, [w[0], w[1]])
        theirs = np.asarray(phase1()([x[0], x[1]], tau, pr, [0, w[0]])).ravel()
        assert np.asarray(xdot).ravel()[:2] == pytest.approx(theirs, rel=1e-12, abs=1e-12)
        n_rigid = float(front_normal_force()([x[0], x[1]], tau, pr, w, rigid.phi0, rigid.wheelbase))
        assert float(n_f) == pytest.approx(n_rigid, rel=1e-12, abs=1e-9)


def test_rear_contact_forces_with_the_trunk_held_are_the_one_body_ones(params):
    """ψ held at 0: the ground's force on the rear wheels (F_t, N) is models.wheelie's, in phase 2 and
    on four wheels, with rolling resistance and slope; moving the trunk changes N (its acceleration
    loads the ground) while the tangential force keeps the wheel's moment balance."""
    from wheeliekit.models.trunk import trunk_rear_contact
    from wheeliekit.models.wheelie import rear_contact_forces, rear_contact_forces_phase1

    body = compose_trunk(params)
    rigid, p, pr = body.rigid, body.to_vector(), body.rigid.to_vector()
    for _ in range(10):
        x = RNG.uniform(-1, 1, 4)
        tau = RNG.uniform(-80, 80)
        ours = np.asarray(trunk_rear_contact(2, True)([*x, 0, 0], [tau, 0], p)).ravel()
        theirs = np.asarray(rear_contact_forces()(x, tau, pr, [0, 0])).ravel()
        assert ours == pytest.approx(theirs, rel=1e-10, abs=1e-8)
        ours1 = np.asarray(trunk_rear_contact(1, True)([x[2], x[3], 0, 0], [tau, 0], p)).ravel()
        theirs1 = np.asarray(rear_contact_forces_phase1()([x[2], x[3]], tau, pr, [0, 0], rigid.phi0,
                                                          rigid.wheelbase)).ravel()
        assert ours1 == pytest.approx(theirs1, rel=1e-10, abs=1e-8)
    still = np.asarray(trunk_rear_contact(2)([0.1, 0, 0, 0, 0.2, 0], [0, 0], p)).ravel()
    swinging = np.asarray(trunk_rear_contact(2)([0.1, 0, 0, 0, 0.2, 2.0], [0, 0], p)).ravel()
    assert swinging[1] != pytest.approx(still[1], rel=1e-3)  # the HAT's centripetal load


def test_held_trunk_hip_torque_is_what_keeps_it_still(nominal):
    """The locked phase's τ_h, fed to the free model, gives ψ̈ = 0 and the same (θ̈, φ̈)."""
    body = compose_trunk(nominal)
    p = body.to_vector()
    x = [0.2, -0.4, 1.0, 2.0, 0.1, 0.0]
    locked, hold, _ = trunk_phase2(True)(x, [40.0, 0], p, [0, 0])
    free = trunk_phase2()(x, [40.0, float(hold)], p, [0, 0])[0]
    assert np.asarray(free).ravel() == pytest.approx(np.asarray(locked).ravel(), abs=1e-10)


def test_backrest_only_pushes(nominal):
    body = compose_trunk(nominal)
    p = body.to_vector()
    off = trunk_phase2()([0, 0, 0, 0, 0.1, 0], [0, 0], p, [0, 0])[2]
    pressed = trunk_phase2()([0, 0, 0, 0, -0.03, 0], [0, 0], p, [0, 0])[2]
    assert float(off) == 0.0 and float(pressed) == pytest.approx(body.k_b * 0.03 ** 2)


def test_leaning_back_lowers_the_liftoff_torque(nominal):
    """Trunk held 10° back: the centre of mass moves back and eq 62's τ_nf falls."""
    body = compose_trunk(nominal)
    upright, back = liftoff_torque_of(body.rigid_at(0.0)), liftoff_torque_of(body.rigid_at(-np.radians(10)))
    shift = body.mh * body.ch * np.sin(np.radians(10)) / (body.Mb + body.mh)
    assert upright.dx_cg - back.dx_cg == pytest.approx(shift, rel=1e-12)
    assert back.tau_liftoff < upright.tau_liftoff - 10.0
