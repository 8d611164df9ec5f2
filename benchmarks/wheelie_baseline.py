"""Baseline: the seed000 wheelie scenario as a plain SciPy script — solve_ivp (RK45, rtol 1e-6) on a
NumPy right-hand side of the same model (eq 19, eqs 34/38, the caster constraint and its plastic
impact), one run at a time, samples every 5 ms by t_eval and the metrics from them with NumPy:
written the way a user would write it from the paper and the SciPy documentation.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp


def _torque(x, r, K, torque_max):
    tau = -(K[0] * x[0] + K[1] * x[1] + K[2] * (x[3] - r))
    return tau if torque_max is None else np.clip(tau, -torque_max, torque_max)


def _accelerations(b, phi, dphi, dtheta, tau, F, d):
    """Eqs 34/38: (θ̈, φ̈) from the 2 × 2 mass matrix."""
    m11 = b.JR + (b.Mr + b.Mc) * b.R ** 2
    m12 = b.Mc * b.R * b.l * np.cos(phi)
    m22 = b.Jc + b.Mc * b.l ** 2
    rolling = b.f_w * (b.Mc + b.Mr) * b.g * np.tanh(dtheta / 1e-2)
    f1 = tau - rolling * b.R + b.Mc * b.R * b.l * dphi ** 2 * np.sin(phi) + F * b.R
    f2 = -tau + b.Mc * b.g * b.l * np.sin(phi) + F * d * np.cos(phi)
    det = m11 * m22 - m12 * m12
    return (m22 * f1 - m12 * f2) / det, (m11 * f2 - m12 * f1) / det


def _theta_ddot_phase1(b, dtheta, tau, F):
    """Eq 19 with rolling resistance and air drag (no wind)."""
    v = b.R * dtheta
    inertia = b.M_total + b.JR / b.R ** 2 + b.caster_term
    rolling = b.f_w * b.M_total * b.g * np.tanh(dtheta / 1e-2)
    return (tau / b.R + F - rolling - b.drag_factor * v * abs(v)) / inertia / b.R


def _normal(b, x, tau, F, d):
    """Caster normal force: eq 38 with φ̈ = 0 and θ̈ from eq 19, over the wheelbase."""
    m12 = b.Mc * b.R * b.l * np.cos(b.phi0)
    moment = -tau + b.Mc * b.g * b.l * np.sin(b.phi0) + F * d * np.cos(b.phi0) \
        - m12 * _theta_ddot_phase1(b, x[3], tau, F)
    return moment / b.wheelbase


def _settle(t, y, band, t_from, t_to):
    w = (t >= t_from) & (t <= t_to)
    tw, yw = t[w], np.abs(y[w])
    if tw.size == 0 or yw[-1] > band:
        return float("nan")
    out = np.flatnonzero(yw > band)
    return 0.0 if out.size == 0 else float(tw[min(out[-1] + 1, tw.size - 1)] - t_from)


def simulate(body, K, torque_max, scenario, rtol: float = 1e-6, fall_angle: float = 0.6,
             sample_dt: float = 0.005) -> dict:
    """One run: final state, events, stable or not, ∫τ² over the rise, peak |τ|, the settling times (SI)."""
    b, K = body, np.asarray(K, float)
    d = scenario.push_height

    def rhs(phase):
        def f(t, x):
            r, (F, _) = scenario.wheel_speed_reference(t), scenario.disturbance(t)
            tau = _torque(x, r, K, torque_max)
            if phase == 1:
                return [0.0, 0.0, x[3], _theta_ddot_phase1(b, x[3], tau, F), tau * tau]
            th, ph = _accelerations(b, x[0], x[1], x[3], tau, F, d)
            return [x[1], ph, x[3], th, tau * tau]
        return f

    def normal(t, x):
        r, (F, _) = scenario.wheel_speed_reference(t), scenario.disturbance(t)
        return _normal(b, x, _torque(x, r, K, torque_max), F, d)

    def touchdown(t, x):
        return x[0] - b.phi0

    def fall(t, x):
        return x[0] + fall_angle

    normal.terminal, normal.direction = True, -1
    touchdown.terminal, touchdown.direction = True, 1
    fall.terminal, fall.direction = True, -1
    grid = np.arange(0.0, scenario.t_final + 0.5 * sample_dt, sample_dt)
    x, t, phase = np.array([b.phi0, 0.0, 0.0, 0.0, 0.0]), 0.0, 1
    stops = [*scenario.breakpoints(), scenario.t_final]
    events, ts, xs = [], [], []
    while t < scenario.t_final - 1e-12:
        if phase == 1 and normal(t, x) <= 0:
            phase = 2
            events.append(("liftoff", t))
        t_stop = next(s for s in stops if s > t + 1e-12)
        t_eval = np.append(grid[(grid >= t) & (grid < t_stop)], t_stop)
        sol = solve_ivp(rhs(phase), (t, t_stop), x, t_eval=t_eval,
                        events=[normal] if phase == 1 else [touchdown, fall], rtol=rtol)
        if sol.status != 1:  # no event: the segment ends at t_stop, the next one samples it
            ts.append(sol.t[:-1])
            xs.append(sol.y[:, :-1])
            x, t = sol.y[:, -1].copy(), t_stop
            continue
        ts.append(sol.t)
        xs.append(sol.y)
        fired = [i for i, te in enumerate(sol.t_events) if te.size]
        t, x = float(sol.t_events[fired[0]][0]), sol.y_events[fired[0]][0].copy()
        if phase == 1:
            phase = 2
            events.append(("liftoff", t))
        elif fired[0] == 0:
            m11 = b.JR + (b.Mr + b.Mc) * b.R ** 2
            m12 = b.Mc * b.R * b.l * np.cos(b.phi0)
            x = np.array([b.phi0, 0.0, x[2], x[3] + m12 / m11 * x[1], x[4]])
            phase = 1
            events.append(("touchdown", t))
        else:
            events.append(("fall", t))
            break
    t_s, x_s = np.concatenate([*ts, [t]]), np.hstack([*xs, x[:, None]])
    r_s = np.array([scenario.wheel_speed_reference(tk) for tk in t_s])
    tau = _torque(x_s[:4], r_s, K, torque_max)
    push = min((s.start for s in scenario.push), default=scenario.t_final)
    step = min((s.start for s in scenario.reference), default=scenario.t_final)
    after = t_s >= push
    peak_after = float(np.abs(x_s[0, after]).max()) if after.any() else float("nan")
    kinds = [k for k, _ in events]
    r_end = scenario.wheel_speed_reference(t)
    stable = "liftoff" in kinds and "touchdown" not in kinds and "fall" not in kinds \
        and abs(x[0]) <= 0.01 and abs(x[3] - r_end) <= 0.05  # the families' criterion
    return {"final": x[:4], "t_end": t, "events": events, "stable": stable,
            "J_rise": float(np.interp(min(scenario.t_rise, t), t_s, x_s[4])),
            "peak_torque": float(np.abs(tau).max()), "peak_phi_after_push": peak_after,
            "settle_rise_s": _settle(t_s, x_s[0], 0.005, 0.0, scenario.t_rise),
            "settle_speed_s": _settle(t_s, x_s[3] - r_s, 0.02 * abs(scenario.wheel_speed_reference(step) or 1.0),
                                      step, min(push, scenario.t_final)),
            "settle_push_s": _settle(t_s, x_s[0], 0.1 * peak_after, push, scenario.t_final)}
