"""Simulation of the forward-tipping phase (models.forward_tip) on its own: from four wheels down
(phase 1, eq 19) until the rear wheels unload, or from a phase-3 state, on to the rear wheels'
landing, a forward tip, the casters leaving the ground or the end of the run.

Events, located by DOP853 (SciPy ``solve_ivp``) as the hybrid simulator locates lift-off and
touchdown: in phase 1 the rear wheels' normal force N_r (``rear_contact_forces_phase1``) falling to
0; in phase 3 γ falling to 0 (landed), γ rising to ``tipping_pitch`` (tipped) and the casters'
normal force N_c falling to 0 (airborne). At N_r = 0 the run switches to phase 3 with γ = γ̇ = 0,
rolling (``tip_start``), if phase 3's γ̈ ≥ 0 there; otherwise the rear wheels, which had been held
down only by the traction they needed, would come straight back down — the run ends "unloaded" (a
chair without slip has no next phase: the wheels would skid). A landing is the plastic impact
``rear_landing`` when its caster impulse is ≥ 0 (four wheels down after it), else
``rear_landing_rocking`` (the casters lift: the chair rocks onto its rear wheels); the run ends
there, and integration into the hybrid simulator's phases comes later.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from wheeliekit.models import WheelieBody
from wheeliekit.models.forward_tip import (caster_normal_force_tip, forward_tip, rear_landing, rear_landing_rocking,
                                           tip_start, tipping_pitch)
from wheeliekit.models.wheelie import phase1, rear_contact_forces_phase1

Torque = Callable[[float, np.ndarray], float]  # τ = torque(t, x) [N·m], x the phase-3 state

TIP_COLUMNS = {
    "t": ("s", "time"), "phase": ("-", "1: four wheels down, 3: tipping forward on the casters"),
    "s": ("m", "caster axle's travel along the ground (phase 1: R·θ, the rear axle's)"),
    "ds": ("m/s", "its rate"), "gamma": ("rad", "frame's forward pitch about the caster axle, φ − φ0"),
    "dgamma": ("rad/s", "its rate"), "theta": ("rad", "rear wheels' absolute angle, forward > 0"),
    "dtheta": ("rad/s", "its rate"), "tau": ("N·m", "motor torque, + on the wheels, − on the frame"),
    "caster_normal": ("N", "the ground's normal force on the casters (phase 1: N_f, phase 3: N_c)"),
    "rear_normal": ("N", "the ground's normal force on the rear wheels (phase 1: N_r; phase 3: 0)"),
}

EVENTS = ("landed", "tipped", "airborne", "unloaded", "end")


@dataclass(frozen=True)
class ForwardTipOptions:
    """Integration settings (SI)."""

    rtol: float = 1e-10
    """Relative tolerance of DOP853 [-]."""
    atol: float = 1e-12
    """Absolute tolerance of DOP853, in the states' units."""
    max_step: float = 0.01
    """Largest step of the integrator [s]."""
    sample_dt: float = 0.002
    """Time between output samples [s]."""


@dataclass(frozen=True)
class ForwardTipResult:
    """One run of ``simulate_forward_tip``.

    ``frame``: the samples on the ``sample_dt`` grid, the switch and the final state (columns and units in
    TIP_COLUMNS). ``event``: what ended it, one of EVENTS ("landed", "tipped", "airborne", "unloaded" —
    the rear wheels unloaded but could not lift —, "end"). ``t_event`` [s]: when. ``peak_pitch`` [rad]:
    the largest γ sampled (0 in phase 1). ``min_caster_normal`` [N]: the least N_c sampled in phase 3
    (NaN without phase 3). ``t_switch`` [s]: the phase 1 → 3 switch (NaN if none). ``landing``:
    "four wheels" (``rear_landing``, after it ``after`` the phase-3 state with γ̇ = 0, rolling) or "rear
    wheels" (``rear_landing_rocking``, ``after`` the phase-2 state (φ, φ̇, θ, θ̇)); "" without a
    landing, and ``after`` the final state. ``impulse`` [N·s]: the landing's (P_t, P_n, P_c) or
    (P_t, P_n); empty without one."""

    frame: pd.DataFrame = field(repr=False)
    event: str
    t_event: float
    peak_pitch: float
    min_caster_normal: float
    t_switch: float
    landing: str
    after: tuple
    impulse: tuple

    def to_dict(self) -> dict:
        """The scalar fields (SI) as a dict, the samples left out."""
        return {"event": self.event, "t_event": self.t_event, "peak_pitch": self.peak_pitch,
                "min_caster_normal": self.min_caster_normal, "t_switch": self.t_switch,
                "landing": self.landing, "after": list(self.after), "impulse": list(self.impulse)}


def _terminal(fn, direction):
    fn.terminal, fn.direction = True, direction
    return fn


def simulate_forward_tip(body: WheelieBody, x0, torque: Torque, t_end: float, r_c: float = 0.1016,
                         options: ForwardTipOptions | None = None, tip_pitch: float | None = None) -> ForwardTipResult:
    """Run the chair ``body`` (on its slope α = body.slope) from ``x0`` under ``torque(t, x)`` [N·m] until
    ``t_end`` [s] or an event (module docstring), casters of radius ``r_c`` [m] (the default is the
    seed-000 chair's 8-inch caster; pass ``params.chair.caster_radius``).

    ``x0``: (θ, θ̇) [rad, rad/s] starts on four wheels (phase 1, eq 19, no wind or push); six numbers
    (s, ṡ, γ, γ̇, θ, θ̇) start in phase 3. ``torque`` always receives the phase-3 state x (in phase 1,
    ``tip_start(R, θ, θ̇)``). ``options``: tolerances and sampling. ``tip_pitch`` [rad]: the pitch that counts
    as a tip, by default ``tipping_pitch(body, r_c)`` (the gravity frame's; ``free_casters=True`` gives the
    free chair's pitch of no return). Returns a ForwardTipResult."""
    o = options or ForwardTipOptions()
    p, caster = body.to_vector(), [body.phi0, body.wheelbase, float(r_c)]
    zero = [0.0, 0.0]
    f1, contact1, f3, normal3 = phase1(), rear_contact_forces_phase1(), forward_tip(), caster_normal_force_tip()
    gamma_tip = tipping_pitch(body, r_c) if tip_pitch is None else float(tip_pitch)
    R = body.R

    def tau_of(t, x, phase):
        return float(torque(t, np.asarray(tip_start(R, x[0], x[1]) if phase == 1 else x, float)))

    def rhs1(t, x):
        return np.asarray(f1(x, tau_of(t, x, 1), p, zero)).ravel()

    def rhs3(t, x):
        return np.asarray(f3(x, tau_of(t, x, 3), p, caster, zero)).ravel()

    def rear_normal(t, x):
        return float(contact1(x, tau_of(t, x, 1), p, zero, body.phi0, body.wheelbase)[1])

    def caster_normal(t, x):
        return float(normal3(x, tau_of(t, x, 3), p, caster, zero)[0])

    grid = np.arange(0.0, float(t_end) + 0.5 * o.sample_dt, o.sample_dt)
    rows, t, x = [], 0.0, np.asarray(x0, float).copy()
    phase = 1 if x.size == 2 else 3
    event, t_switch, landing, after, impulse = "end", float("nan"), "", (), ()

    def record(ts, xs, ph):
        for k, tk in enumerate(ts):
            xk = xs[:, k]
            if ph == 1:
                full = tip_start(R, xk[0], xk[1])
                Nr = rear_normal(tk, xk)
                rows.append((tk, 1, *full, tau_of(tk, xk, 1), (body.Mc + body.Mr) * body.g * np.cos(body.slope) - Nr,
                             Nr))
            else:
                rows.append((tk, 3, *xk, tau_of(tk, xk, 3), caster_normal(tk, xk), 0.0))

    while t < t_end:
        if phase == 1:
            if rear_normal(t, x) > 0.0:  # else the rear wheels are unloaded already
                sol = solve_ivp(rhs1, (t, t_end), x, method="DOP853", events=[_terminal(rear_normal, -1)],
                                dense_output=True,
                                rtol=o.rtol, atol=o.atol, max_step=o.max_step)
                inside = grid[(grid >= t) & (grid < sol.t[-1])]
                if inside.size:
                    record(inside, sol.sol(inside), 1)
                t, x = float(sol.t[-1]), sol.y[:, -1].copy()
                if not sol.t_events[0].size:
                    record([t], x[:, None], 1)
                    after = tuple(float(v) for v in tip_start(R, x[0], x[1]))
                    break
            record([t], x[:, None], 1)
            t_switch, x3 = t, np.asarray(tip_start(R, x[0], x[1]), float)
            if float(rhs3(t, x3)[3]) < 0.0:  # phase 3 would put the rear wheels straight back down
                event, after = "unloaded", tuple(float(v) for v in x3)
                break
            phase, x = 3, x3
            continue
        if caster_normal(t, x) <= 0.0:
            record([t], x[:, None], 3)
            event, after = "airborne", tuple(float(v) for v in x)
            break
        events = [_terminal(lambda tt, xx: xx[2], -1), _terminal(lambda tt, xx: xx[2] - gamma_tip, 1),
                  _terminal(caster_normal, -1)]
        sol = solve_ivp(rhs3, (t, t_end), x, method="DOP853", events=events, dense_output=True,
                        rtol=o.rtol, atol=o.atol, max_step=o.max_step)
        inside = grid[(grid >= t) & (grid < sol.t[-1])]
        if inside.size:
            record(inside, sol.sol(inside), 3)
        t, x = float(sol.t[-1]), sol.y[:, -1].copy()
        record([t], x[:, None], 3)
        fired = [i for i, te in enumerate(sol.t_events) if te.size]
        if not fired:
            after = tuple(float(v) for v in x)
            break
        event = ("landed", "tipped", "airborne")[fired[0]]
        after = tuple(float(v) for v in x)
        if event == "landed":
            x[2] = 0.0  # the located root, exactly
            four, P = (np.asarray(v, float).ravel() for v in rear_landing()(x, p, caster))
            if P[2] >= 0.0:
                landing, after, impulse = "four wheels", tuple(float(v) for v in four), tuple(float(v) for v in P)
            else:
                rock, P2 = (np.asarray(v, float).ravel() for v in rear_landing_rocking()(x, p, caster))
                landing, after, impulse = "rear wheels", tuple(float(v) for v in rock), tuple(float(v) for v in P2)
        break
    frame = pd.DataFrame(rows, columns=list(TIP_COLUMNS)).sort_values("t", kind="stable").reset_index(drop=True)
    tipping = frame[frame["phase"] == 3]
    return ForwardTipResult(
        frame=frame, event=event, t_event=float(t), peak_pitch=float(frame["gamma"].max()),
        min_caster_normal=float(tipping["caster_normal"].min()) if len(tipping) else float("nan"),
        t_switch=t_switch, landing=landing, after=after, impulse=impulse)
