"""The forward-tipping phase (models.forward_tip, sim.forward_tip): Lagrange's equations against an
independent Newton–Euler derivation, energy, work and momentum along exact trajectories, the switch
from four wheels, the rear wheels' landing, the tipping pitch and the chair's behaviour on a 10°
downhill. Each assertion states the expected value, ours and the tolerance."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wheeliekit.models import compose
from wheeliekit.models.forward_tip import (caster_normal_force_tip, centre_of_mass_at_rest, forward_tip,
                                           forward_tip_energy, forward_tip_momentum, rear_landing,
                                           rear_landing_rocking, tip_start, tipping_pitch)
from wheeliekit.models.stability import stability_of
from wheeliekit.models.wheelie import SIGN_SMOOTHING, front_normal_force, phase1, rear_contact_forces_phase1
from wheeliekit.sim.forward_tip import simulate_forward_tip

RNG = np.random.default_rng(2027)
ZERO = [0.0, 0.0]


@pytest.fixture(scope="module")
def chair(nominal):
    """The seed-000 body and its caster radius [m]."""
    return compose(nominal), nominal.chair.caster_radius


def _on(body, slope=0.0, f_w=0.0):
    return dataclasses.replace(body, slope=slope, f_w=f_w)


def _caster(body, r_c):
    return [body.phi0, body.wheelbase, r_c]


def _newton_euler(body, r_c, x, tau):
    """(s̈, γ̈, θ̈, N_c) from the free-body equations of the upper body + frame and of the wheels, with the
    axle force (A_x, A_y) on the wheels and the casters' normal force N_c unknown, the casters' rolling
    resistance F_c = −f_w·N_c·tanh(ṡ/σ) at their axle: six linear equations, solved."""
    _, ds, g_, dg, _, _ = x
    Mc, Mr, Jc, JR, l, R, L, g = body.Mc, body.Mr, body.Jc, body.JR, body.l, body.R, body.wheelbase, body.g
    a, phi = body.slope, body.phi0 + g_
    # from the caster axle: the rear axle (−L, R − r_c) turned clockwise by γ; the upper body l along φ
    rr = np.array([-L * math.cos(g_) + (R - r_c) * math.sin(g_), L * math.sin(g_) + (R - r_c) * math.cos(g_)])
    ru = rr + l * np.array([math.sin(phi), math.cos(phi)])
    k = body.f_w * math.tanh(ds / SIGN_SMOOTHING)

    def acc(r):  # a point of the frame: a = s̈·x̂ + (γ̈·r_y, −γ̈·r_x) − γ̇²·r, as rows over (s̈, γ̈) and a rest
        return np.array([[1.0, r[1]], [0.0, -r[0]]]), -dg ** 2 * r

    Au, bu = acc(ru)
    Ar, br = acc(rr)
    # unknowns z = (s̈, γ̈, θ̈, A_x, A_y, N_c); clockwise moments about the upper body's centre of mass
    E, f = np.zeros((6, 6)), np.zeros(6)
    E[0, :2], E[0, 3], E[0, 5], f[0] = Mc * Au[0], 1.0, k, -Mc * bu[0] - Mc * g * math.sin(a)
    E[1, :2], E[1, 4], E[1, 5], f[1] = Mc * Au[1], 1.0, -1.0, -Mc * bu[1] - Mc * g * math.cos(a)
    E[2, :2], E[2, 3], f[2] = Mr * Ar[0], -1.0, -Mr * br[0] - Mr * g * math.sin(a)
    E[3, :2], E[3, 4], f[3] = Mr * Ar[1], -1.0, -Mr * br[1] - Mr * g * math.cos(a)
    E[4, 2], f[4] = JR, tau
    dr, dc = rr - ru, -ru  # the rear axle and the caster axle from the upper body's centre of mass
    # Jc·γ̈ = −τ + cw(−A at the rear axle) + cw((F_c, N_c) at the caster axle), cw(F at d) = −(d_x·F_y − d_y·F_x)
    E[5, 1] = Jc
    E[5, 3], E[5, 4] = dr[1], -dr[0]  # cw(−A) = d_x·A_y − d_y·A_x, moved to the left-hand side
    E[5, 5] = dc[0] + dc[1] * k  # cw((−k·N_c, N_c)) = −(d_x + d_y·k)·N_c
    f[5] = -tau
    z = np.linalg.solve(E, f)
    return z[0], z[1], z[2], z[5]


@pytest.mark.parametrize("slope", [0.0, 0.1, -0.1])
@pytest.mark.parametrize("f_w", [0.0, 0.02])
def test_lagrange_equals_newton_euler(chair, slope, f_w):
    """At 25 random states and torques the Lagrange model's (s̈, γ̈, θ̈) and N_c equal the Newton–Euler
    free-body solution to 1e-9 relative (of the largest acceleration, resp. of M·g), and the casters'
    along-ground force is their rolling resistance −f_w·N_c·tanh(ṡ/σ) to 1e-9 N."""
    body, r_c = chair
    body = _on(body, slope, f_w)
    p, cas = body.to_vector(), _caster(body, r_c)
    f, forces = forward_tip(), caster_normal_force_tip()
    worst_acc = worst_n = worst_f = 0.0
    for _ in range(25):
        x = [RNG.uniform(-1, 1), RNG.uniform(-2, 2), RNG.uniform(0, 0.8), RNG.uniform(-3, 3),
             RNG.uniform(-5, 5), RNG.uniform(-8, 8)]
        tau = RNG.uniform(-150, 150)
        xd = np.asarray(f(x, tau, p, cas, ZERO)).ravel()
        N_c, F_c = (float(v) for v in forces(x, tau, p, cas, ZERO))
        ne = _newton_euler(body, r_c, x, tau)
        ours = np.array([xd[1], xd[3], xd[5]])
        scale = max(1.0, np.abs(ne[:3]).max())
        worst_acc = max(worst_acc, np.abs(ours - ne[:3]).max() / scale)
        worst_n = max(worst_n, abs(N_c - ne[3]) / ((body.Mc + body.Mr) * body.g))
        worst_f = max(worst_f, abs(F_c + f_w * N_c * math.tanh(x[1] / SIGN_SMOOTHING)))
    print(f"α {slope:+.1f}, f_w {f_w}: accelerations {worst_acc:.1e}, N_c {worst_n:.1e} relative, F_c {worst_f:.1e} N")
    assert worst_acc < 1e-9, f"accelerations: Newton–Euler = Lagrange expected, worst relative {worst_acc:.2e}, tol 1e-9"
    assert worst_n < 1e-9, f"N_c: Newton–Euler = Newton expected, worst relative {worst_n:.2e}, tol 1e-9"
    assert worst_f < 1e-9, f"F_c: rolling resistance expected, worst {worst_f:.2e} N, tol 1e-9 N"


def _integrate(body, r_c, x0, tau_of, t_end=2.0, extra=None):
    p, cas = body.to_vector(), _caster(body, r_c)
    f = forward_tip()

    def rhs(t, z):
        x = z[:6]
        tau = tau_of(t)
        xd = np.asarray(f(x, tau, p, cas, ZERO)).ravel()
        return [*xd, tau * (x[5] - x[3])]  # the motor's power τ·(θ̇ − φ̇), φ̇ = γ̇

    return solve_ivp(rhs, (0.0, t_end), [*x0, 0.0], method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)


TIPPING = [0.0, 1.0, 0.05, 0.3, 0.0, 3.0]  # s, ṡ [m/s], γ, γ̇ [rad/s], θ, θ̇ [rad/s]


@pytest.mark.parametrize("slope", [0.0, -0.1])
def test_energy_is_conserved_without_torque(chair, slope):
    """τ = 0, f_w = 0, from γ = 0.05, γ̇ = 0.3, ṡ = 1 m/s, θ̇ = 3 rad/s over 2 s (the equations as they are,
    no events): |E(t) − E(0)| ≤ 1e-9·(the largest kinetic energy on the way) at 201 samples — E itself
    is measured from an arbitrary datum, so the kinetic energy is the scale."""
    body, r_c = chair
    body = _on(body, slope)
    p, cas = body.to_vector(), _caster(body, r_c)
    sol = _integrate(body, r_c, TIPPING, lambda t: 0.0)
    energy = forward_tip_energy()
    ts = np.linspace(0, 2, 201)
    E = np.array([float(energy(sol.sol(t)[:6], p, cas)) for t in ts])
    V = np.array([float(energy(_at_rest(sol.sol(t)[:6]), p, cas)) for t in ts])
    scale = float(np.max(E - V))
    drift = float(np.max(np.abs(E - E[0])))
    print(f"α {slope}: max |ΔE| {drift:.2e} J, largest T {scale:.3f} J")
    assert drift <= 1e-9 * scale, f"|ΔE| expected 0, ours {drift:.2e} J, tol 1e-9·{scale:.3f} J"


def _at_rest(x):
    return [x[0], 0.0, x[2], 0.0, x[4], 0.0]


@pytest.mark.parametrize("slope", [0.0, 0.1])
def test_the_motors_work_is_the_change_of_energy(chair, slope):
    """τ(t) = 40·sin(3t) + 10 N·m: E(t) − E(0) = ∫τ·(θ̇ − φ̇) dt over 2 s to 1e-7 of ∫|τ·(θ̇ − φ̇)| dt."""
    body, r_c = chair
    body = _on(body, slope)
    p, cas = body.to_vector(), _caster(body, r_c)
    tau_of = lambda t: 40.0 * math.sin(3.0 * t) + 10.0
    sol = _integrate(body, r_c, TIPPING, tau_of)
    ts = np.linspace(0, 2, 201)
    energy = forward_tip_energy()
    E = np.array([float(energy(sol.sol(t)[:6], p, cas)) for t in ts])
    W = np.array([sol.sol(t)[6] for t in ts])
    power = np.abs([tau_of(t) * (sol.sol(t)[5] - sol.sol(t)[3]) for t in ts])
    scale = float(np.trapezoid(power, ts))
    miss = float(np.max(np.abs(E - E[0] - W)))
    print(f"α {slope}: max |ΔE − W| {miss:.2e} J of ∫|P| dt {scale:.1f} J")
    assert miss <= 1e-7 * scale, f"ΔE − W expected 0, ours {miss:.2e} J, tol 1e-7·{scale:.1f} J"


@pytest.mark.parametrize("slope", [0.0, 0.1, -0.1])
def test_along_ground_momentum(chair, slope):
    """τ = 25 N·m (internal), free casters, f_w = 0: no external force along the ground but the weight's
    −M·g·sin α, so p_x(t) = p_x(0) − M·g·sin α·t, to 1e-9 of M·(1 m/s) over 2 s (level: conserved)."""
    body, r_c = chair
    body = _on(body, slope)
    p, cas = body.to_vector(), _caster(body, r_c)
    sol = _integrate(body, r_c, TIPPING, lambda t: 25.0)
    momentum = forward_tip_momentum()
    mass = body.Mc + body.Mr
    ts = np.linspace(0, 2, 101)
    px = np.array([float(momentum(sol.sol(t)[:6], p, cas)[0]) for t in ts])
    expected = px[0] - mass * body.g * math.sin(slope) * ts
    miss = float(np.max(np.abs(px - expected)))
    print(f"α {slope}: max |p_x − expected| {miss:.2e} kg·m/s")
    assert miss <= 1e-9 * mass, f"p_x(t) expected p_x(0) − M·g·sin α·t, miss {miss:.2e} kg·m/s, tol 1e-9·{mass:.2f}"


@pytest.mark.parametrize("slope", [0.0, -0.1745])
def test_phase_3_with_phase_1s_rear_forces_is_phase_1(chair, slope):
    """Phase 3 with phase 1's ground force on the rear wheels (F_t, N_r of rear_contact_forces_phase1)
    applied as w, at γ = γ̇ = 0 rolling (tip_start), is phase 1: γ̈ = 0, s̈ = R·θ̈₁, θ̈ = θ̈₁ and
    N_c = N_f (front_normal_force), at random speeds and torques, to 1e-9 (relative to 1 rad/s² and
    M·g). At the switch N_r = 0 this is phase 3's N_c = phase 1's N_f — with phase 1's traction still on."""
    body, r_c = chair
    body = _on(body, slope)
    p, cas = body.to_vector(), _caster(body, r_c)
    worst = 0.0
    for _ in range(20):
        x1, tau = [RNG.uniform(-2, 2), RNG.uniform(-5, 5)], RNG.uniform(-250, 100)
        F_t, N_r = (float(v) for v in rear_contact_forces_phase1()(x1, tau, p, ZERO, body.phi0, body.wheelbase))
        N_f = float(front_normal_force()(x1, tau, p, ZERO, body.phi0, body.wheelbase))
        dd1 = float(phase1()(x1, tau, p, ZERO)[1])
        x3 = tip_start(body.R, *x1)
        xd = np.asarray(forward_tip()(x3, tau, p, cas, [F_t, N_r])).ravel()
        N_c = float(caster_normal_force_tip()(x3, tau, p, cas, [F_t, N_r])[0])
        worst = max(worst, abs(xd[3]), abs(xd[1] - body.R * dd1), abs(xd[5] - dd1),
                    abs(N_c - N_f) / ((body.Mc + body.Mr) * body.g))
    assert worst < 1e-9, f"phase 3 + phase 1's rear forces = phase 1 expected, worst {worst:.2e}, tol 1e-9"


def test_at_the_switch_the_lost_traction_puts_the_rear_wheels_back(chair):
    """On a 10° downhill, at the braking torque where phase 1's N_r reaches 0, the rear wheels still need
    phase 1's traction F_t < 0. Leaving the ground they lose it, so phase 3's accelerations are phase 1's
    less M⁻¹·Q(F_t), Q(F_t) = F_t·(1, R − r_c, −R): γ̈ = −F_t·M·((R − r_c) − h_G)/det, h_G the centre of
    mass's height above the caster axle, det = M·J_O − (M·h_G)² (J_O the inertia about the caster axle)
    — negative, since h_G > R − r_c: braking alone cannot lift the rear wheels (they would skid first).
    N_c − N_f = M·(−x_0)·γ̈ < 0 by Newton normal to the ground. Both to 1e-9 relative."""
    from scipy.optimize import brentq

    body, r_c = chair
    body = _on(body, -math.radians(10))
    p, cas = body.to_vector(), _caster(body, r_c)
    x1 = [0.0, 1.0 / body.R]
    rear = rear_contact_forces_phase1()
    tau = brentq(lambda u: float(rear(x1, u, p, ZERO, body.phi0, body.wheelbase)[1]), -2000.0, 0.0, xtol=1e-13)
    F_t = float(rear(x1, tau, p, ZERO, body.phi0, body.wheelbase)[0])
    N_f = float(front_normal_force()(x1, tau, p, ZERO, body.phi0, body.wheelbase))
    x3 = tip_start(body.R, *x1)
    ddgamma = float(forward_tip()(x3, tau, p, cas, ZERO)[3])
    N_c = float(caster_normal_force_tip()(x3, tau, p, cas, ZERO)[0])
    mass = body.Mc + body.Mr
    x0, h = centre_of_mass_at_rest(body, r_c)
    # the inertia about the caster axle: the wheels at the axle, the upper body about its centre of mass
    rr = np.array([-body.wheelbase, body.R - r_c])
    ru = rr + body.l * np.array([math.sin(body.phi0), math.cos(body.phi0)])
    J_O = body.Jc + body.Mc * ru @ ru + body.Mr * rr @ rr
    expected = -F_t * mass * ((body.R - r_c) - h) / (mass * J_O - (mass * h) ** 2)
    print(f"switch τ {tau:.2f} N·m, F_t {F_t:.1f} N, γ̈ {ddgamma:.4f} (closed form {expected:.4f}) rad/s², "
          f"N_c {N_c:.1f} N, N_f {N_f:.1f} N")
    assert F_t < 0 and ddgamma < 0, f"braking traction and γ̈ < 0 expected, F_t {F_t:.1f} N, γ̈ {ddgamma:.4f}"
    assert ddgamma == pytest.approx(expected, rel=1e-9), f"γ̈ expected {expected:.6f}, ours {ddgamma:.6f}, rel 1e-9"
    assert N_c - N_f == pytest.approx(mass * (-x0) * ddgamma, rel=1e-9), \
        f"N_c − N_f expected {mass * -x0 * ddgamma:.4f} N, ours {N_c - N_f:.4f} N, rel 1e-9"


def _kinetic(x, p, cas):
    energy = forward_tip_energy()
    return float(energy(x, p, cas)) - float(energy(_at_rest(x), p, cas))


def test_the_four_wheel_landing(chair):
    """rear_landing at 20 random pre-impact states (γ = 0, γ̇ < 0) on α = −0.1: γ̇⁺ = 0, ṡ⁺ = R·θ̇⁺
    (exactly), R·p_x + J_R·θ̇ kept and the chair's angular momentum about the rear contact changed by
    L·P_c to 1e-9 relative; the kinetic energy after ≤ before (to 1e-12 J)."""
    body, r_c = chair
    body = _on(body, -0.1)
    p, cas = body.to_vector(), _caster(body, r_c)
    for _ in range(20):
        x = [RNG.uniform(-1, 1), RNG.uniform(-2, 2), 0.0, -RNG.uniform(0.05, 3), RNG.uniform(-5, 5),
             RNG.uniform(-8, 8)]
        after, P = (np.asarray(v, float).ravel() for v in rear_landing()(x, p, cas))
        assert after[3] == 0.0 and after[1] == pytest.approx(body.R * after[5], rel=1e-12)
        before_T, after_T = _kinetic(x, p, cas), _kinetic(after, p, cas)
        assert after_T <= before_T + 1e-12, f"T⁺ ≤ T⁻ expected, {after_T:.6f} > {before_T:.6f} J"
        kept = [body.R * float(forward_tip_momentum()(y, p, cas)[0]) + body.JR * y[5] for y in (x, after)]
        assert kept[1] == pytest.approx(kept[0], rel=1e-9, abs=1e-9), f"R·p_x + J_R·θ̇ kept: {kept}"
        H = [_angular_momentum_about_rear_contact(body, r_c, y) for y in (x, after)]
        assert H[1] - H[0] == pytest.approx(body.wheelbase * P[2], rel=1e-9, abs=1e-9), \
            f"ΔH_C expected L·P_c = {body.wheelbase * P[2]:.6f}, ours {H[1] - H[0]:.6f} N·m·s"


def test_the_rocking_landing(chair):
    """rear_landing_rocking (the impulse at the rear contact only): the angular momentum about the rear
    contact and R·p_x + J_R·θ̇ kept (1e-9 relative), the kinetic energy after ≤ before, and its φ̇⁺ < 0
    (the casters lift) exactly when the four-wheel landing's caster impulse P_c < 0. For the seed-000
    chair landing from a pure pivot (ṡ = θ̇ = 0, γ̇ = −1 rad/s) P_c < 0: it rocks onto its rear wheels."""
    body, r_c = chair
    body = _on(body, 0.0)
    p, cas = body.to_vector(), _caster(body, r_c)
    for k in range(20):
        x = [0.0, RNG.uniform(-2, 2), 0.0, -RNG.uniform(0.05, 3), 0.0, RNG.uniform(-8, 8)]
        if k == 0:
            x = [0.0, 0.0, 0.0, -1.0, 0.0, 0.0]
        x2 = np.asarray(rear_landing_rocking()(x, p, cas)[0], float).ravel()
        P_c = float(np.asarray(rear_landing()(x, p, cas)[1]).ravel()[2])
        if k == 0:
            assert P_c < 0 and x2[1] < 0, f"pure pivot: P_c < 0 and φ̇⁺ < 0 expected, ours {P_c:.3f}, {x2[1]:.3f}"
        assert (x2[1] < 0) == (P_c < 0), f"φ̇⁺ < 0 ⇔ P_c < 0 expected: φ̇⁺ {x2[1]:.4f}, P_c {P_c:.4f}"
        # the phase-2 state as a phase-3-like pair of velocities: axle (R·θ̇, 0), frame φ̇, wheels θ̇
        T_before = _kinetic(x, p, cas)
        M11 = body.JR + (body.Mr + body.Mc) * body.R ** 2
        m12 = body.Mc * body.R * body.l * math.cos(body.phi0)
        m22 = body.Jc + body.Mc * body.l ** 2
        T_after = 0.5 * (M11 * x2[3] ** 2 + 2 * m12 * x2[3] * x2[1] + m22 * x2[1] ** 2)
        assert T_after <= T_before + 1e-12, f"T⁺ ≤ T⁻ expected, {T_after:.6f} > {T_before:.6f} J"
        H0 = _angular_momentum_about_rear_contact(body, r_c, x)
        H1 = _phase2_angular_momentum_about_contact(body, x2)
        assert H1 == pytest.approx(H0, rel=1e-9, abs=1e-9), f"H_C kept expected {H0:.6f}, ours {H1:.6f}"


def _angular_momentum_about_rear_contact(body, r_c, x):
    """Counter-clockwise angular momentum [N·m·s] of the chair in phase 3 about the rear wheels' ground
    point below the axle, at γ = 0."""
    _, ds, _, dg, _, dth = x
    rr = np.array([-body.wheelbase, body.R - r_c])
    ru = rr + body.l * np.array([math.sin(body.phi0), math.cos(body.phi0)])
    vel = lambda r: np.array([ds + dg * r[1], -dg * r[0]])
    cross = lambda a, b: a[0] * b[1] - a[1] * b[0]
    contact = rr - np.array([0.0, body.R])
    return (cross(rr - contact, body.Mr * vel(rr)) + cross(ru - contact, body.Mc * vel(ru))
            - body.JR * dth - body.Jc * dg)


def _phase2_angular_momentum_about_contact(body, x2):
    phi, dphi, _, dth = x2
    v_axle = np.array([body.R * dth, 0.0])
    r_u = body.l * np.array([math.sin(phi), math.cos(phi)])
    v_u = v_axle + dphi * np.array([r_u[1], -r_u[0]])
    cross = lambda a, b: a[0] * b[1] - a[1] * b[0]
    axle = np.array([0.0, body.R])
    return (cross(axle, body.Mr * v_axle) + cross(axle + r_u, body.Mc * v_u) - body.JR * dth - body.Jc * dphi)


def test_tipping_pitch_meets_the_static_forward_tip(chair):
    """With r_c = 0 on the slope −forward_tip_rad of models.stability (the platform slope at which the
    rear wheels lift, pivoting about the caster's contact) the tipping pitch is 0 (to 1e-12 rad); with
    the seed's r_c it is the potential's maximum over γ at a fixed caster position (central difference
    of V, 1e-6 of M·g·1 m/rad), on level ground and on α = −0.1745."""
    body, r_c = chair
    static = stability_of(body, body.Mr)
    at_the_slope = _on(body, -static.forward_tip_rad)
    assert abs(tipping_pitch(at_the_slope, 0.0)) < 1e-12, \
        f"γ_tip expected 0, ours {tipping_pitch(at_the_slope, 0.0):.3e} rad, tol 1e-12"
    for slope in (0.0, -0.1745):
        b = _on(body, slope)
        p, cas, gamma = b.to_vector(), _caster(b, r_c), tipping_pitch(b, r_c)
        V = lambda g_, p=p, cas=cas: float(forward_tip_energy()([0.0, 0.0, g_, 0.0, 0.0, 0.0], p, cas))
        h = 1e-5
        slope_of_V = (V(gamma + h) - V(gamma - h)) / (2 * h)
        weight = (b.Mc + b.Mr) * b.g
        print(f"α {slope}: γ_tip {gamma:.5f} rad, dV/dγ {slope_of_V:.2e} J/rad")
        assert abs(slope_of_V) < 1e-6 * weight, f"dV/dγ expected 0 at γ_tip, ours {slope_of_V:.3e}"
        assert V(gamma + 0.01) < V(gamma) and V(gamma - 0.01) < V(gamma)


def test_on_free_casters_the_chair_pitches_back_below_its_pitch_of_no_return(chair):
    """On a 10° downhill the gravity-frame tipping pitch is α lower than the free chair's
    (atan2(−x_0, y_0)); at rest between the two (τ = 0) the chair pitches back, γ̈ < 0, and just past
    the free one it pitches on, γ̈ > 0."""
    body, r_c = chair
    body = _on(body, -math.radians(10))
    p, cas = body.to_vector(), _caster(body, r_c)
    still, free = tipping_pitch(body, r_c), tipping_pitch(body, r_c, free_casters=True)
    assert free - still == pytest.approx(math.radians(10), rel=1e-12)
    ddg = lambda g_: float(forward_tip()([0, 0, g_, 0, 0, 0], 0.0, p, cas, ZERO)[3])
    between, beyond = ddg(0.5 * (still + free)), ddg(free + 0.01)
    print(f"γ_tip {still:.4f}, free {free:.4f} rad; γ̈ between {between:.4f}, beyond {beyond:.4f} rad/s²")
    assert between < 0 < beyond


def test_on_a_10_degree_downhill(chair):
    """Four wheels down at 1 m/s on a 10° downhill: a braking torque of 100 N·m keeps the rear wheels
    loaded for 1 s ("end"), one of 300 N·m unloads them at once ("unloaded": they could only lift by
    skidding). With the rear wheels just off the ground (γ = γ̇ = 0), braking the free wheels pitches
    the frame forward by reaction: 600 N·m makes γ grow, 300 N·m does not (it lands at once). From
    γ̇ = 3 rad/s the chair tips ("tipped", at γ_tip); from γ̇ = 0.5 rad/s it lands ("landed", γ̇⁺ or
    the rocking landing's φ̇⁺ and a positive N_c all the way)."""
    body, r_c = chair
    body = _on(body, -math.radians(10))
    v = 1.0 / body.R
    small = simulate_forward_tip(body, [0.0, v], lambda t, x: -100.0, 1.0, r_c=r_c)
    large = simulate_forward_tip(body, [0.0, v], lambda t, x: -300.0, 1.0, r_c=r_c)
    assert small.event == "end" and small.frame["rear_normal"].min() > 0, small.to_dict()
    assert large.event == "unloaded" and large.t_switch == 0.0, large.to_dict()
    lift = simulate_forward_tip(body, [0.0, 1.0, 0.0, 0.0, 0.0, v], lambda t, x: -600.0, 0.2, r_c=r_c)
    stay = simulate_forward_tip(body, [0.0, 1.0, 0.0, 0.0, 0.0, v], lambda t, x: -300.0, 0.2, r_c=r_c)
    assert lift.peak_pitch > 1e-3, f"γ grows expected, peak {lift.peak_pitch:.2e} rad"
    assert stay.event == "landed" and stay.peak_pitch == 0.0, stay.to_dict()
    tip = simulate_forward_tip(body, [0.0, 1.0, 0.0, 3.0, 0.0, v], lambda t, x: 0.0, 2.0, r_c=r_c)
    land = simulate_forward_tip(body, [0.0, 1.0, 0.0, 0.5, 0.0, v], lambda t, x: 0.0, 2.0, r_c=r_c)
    print(f"tip at {tip.t_event:.4f} s, γ {tip.peak_pitch:.4f} (γ_tip {tipping_pitch(body, r_c):.4f}); "
          f"land at {land.t_event:.4f} s, peak γ {land.peak_pitch:.4f}, {land.landing}, min N_c {land.min_caster_normal:.1f} N")
    assert tip.event == "tipped" and tip.peak_pitch == pytest.approx(tipping_pitch(body, r_c), abs=1e-9)
    assert land.event == "landed" and land.min_caster_normal > 0 and land.landing in ("four wheels", "rear wheels")
    assert land.frame["gamma"].iloc[-1] == pytest.approx(0.0, abs=1e-9)
