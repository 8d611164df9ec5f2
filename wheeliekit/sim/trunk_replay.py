"""Replay of a trunk-assisted lift-off by the exact hybrid simulator of the trunk model.

The optimum of ocp/trunk_liftoff.py is a collocation solution: it satisfies the dynamics only at its
collocation points. Here the same equations (models/trunk.py) are integrated by an adaptive
Runge–Kutta method with located events: phase 1 (frame on the casters) until the casters' normal
force N_f reaches zero, phase 2 (on the rear wheels) from there, with a caster touchdown (φ back at
φ0) or a rearward fall ending the run. The optimum's torques are applied as feedforward with light
state feedback, u = u*(t) − K·(x − x*(t)): the motor's and the hip's LQR gain about the final balance
(φ, φ̇, θ̇, ψ, ψ̇; θ does not enter the dynamics), and on the casters a PD on the trunk alone (the motor
is off before lift-off, as in the optimum). After the optimum's end the reference holds its final
state for ``hold_s``. A replay that reaches balance with a feedback small beside the feedforward
shows the optimum is a motion of the model, not an artefact of its discretisation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_are

from wheeliekit.models.trunk import TrunkBody, trunk_com, trunk_phase1, trunk_phase2

REPLAY_COLUMNS = {
    "t": ("s", "time from the optimum's lift-off"),
    "phase": ("-", "1: frame on the casters, 2: on the rear wheels"),
    "phi": ("rad", "frame angle (eqs 34/38's φ), forward > 0"), "dphi": ("rad/s", "frame angular velocity"),
    "theta": ("rad", "rear wheel angle"), "dtheta": ("rad/s", "rear wheel angular velocity"),
    "psi": ("rad", "trunk angle relative to the frame"), "dpsi": ("rad/s", "trunk angular velocity"),
    "tau": ("N·m", "motor torque applied (feedforward + feedback)"),
    "tau_h": ("N·m", "hip torque applied (feedforward + feedback)"),
    "tau_feedback": ("N·m", "the feedback part of the motor torque"),
    "tau_h_feedback": ("N·m", "the feedback part of the hip torque"),
    "com_x": ("m", "upper body's centre of mass forward of the axle (0: balanced)"),
}
_PHASE2_FEEDBACK_STATES = (0, 1, 3, 4, 5)  # φ, φ̇, θ̇, ψ, ψ̇ of x = (φ, φ̇, θ, θ̇, ψ, ψ̇)


@dataclass(frozen=True)
class ReplayGains:
    """Weights of the feedback (SI): LQR state scales [rad, rad/s, rad/s, rad, rad/s] and input
    scales [N·m] (Bryson's rule, Q = diag(1/x²), R = diag(1/u²)); the trunk PD on the casters."""

    state_scale: tuple = (0.05, 0.5, 2.0, 0.1, 1.0)
    """Bryson scales of (φ, φ̇, θ̇, ψ, ψ̇) [rad, rad/s, rad/s, rad, rad/s]."""
    input_scale: tuple = (50.0, 50.0)
    """Bryson scales of the motor and hip torques (τ, τ_h) [N·m]."""
    psi_kp: float = 300.0
    """Proportional gain of the trunk PD on the casters [N·m/rad]."""
    psi_kd: float = 30.0
    """Derivative gain of the trunk PD on the casters [N·m·s/rad]."""


@dataclass(frozen=True)
class TrunkReplay:
    """Outcome of a replay: the simulated trajectory and how far it stayed from the optimum."""

    trajectory: pd.DataFrame = field(repr=False)
    """The simulated samples (columns in REPLAY_COLUMNS, SI)."""
    liftoff_time: float
    """When the casters left the ground [s] (the optimum: 0; NaN if they never did)."""
    ended: str
    """``hold`` (ran to the end), ``touchdown``, ``fall``, or ``casters never left``."""
    final: dict
    """The last state (REPLAY_COLUMNS' names, SI)."""
    max_phi_error: float
    """Largest |φ − φ*| in phase 2 up to the optimum's end [rad] (inf without phase 2)."""
    max_psi_error: float
    """Largest |ψ − ψ*| up to the optimum's end [rad]."""
    feedback_share: float
    """RMS of the feedback torques over RMS of the applied ones, feedforward + feedback (both inputs) [-]."""

    def balanced(self, com_tol: float = 5e-3, rate_tol: float = 0.05) -> bool:
        """True if the run held on the rear wheels to its end with |com_x| ≤ com_tol [m] and the
        angular rates |φ̇|, |θ̇|, |ψ̇| ≤ rate_tol [rad/s]."""
        f = self.final
        return (self.ended == "hold" and abs(f["com_x"]) <= com_tol
                and max(abs(f["dphi"]), abs(f["dtheta"]), abs(f["dpsi"])) <= rate_tol)


def _lqr(body_vector, x_bal, u_bal, gains: ReplayGains) -> np.ndarray:
    """The LQR gain of phase 2 linearised at the balance (x_bal, u_bal), on the feedback states."""
    x, u = ca.SX.sym("x", 6), ca.SX.sym("u", 2)
    xdot = trunk_phase2(False)(x, u, body_vector, ca.DM.zeros(2))[0]
    jac = ca.Function("balance_linearisation", [x, u], [ca.jacobian(xdot, x), ca.jacobian(xdot, u)])
    A, B = (np.asarray(m) for m in jac(x_bal, u_bal))
    keep = list(_PHASE2_FEEDBACK_STATES)
    A, B = A[np.ix_(keep, keep)], B[keep, :]
    Q = np.diag(1.0 / np.square(gains.state_scale))
    R = np.diag(1.0 / np.square(gains.input_scale))
    P = solve_continuous_are(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P)


def replay_trunk_liftoff(result, body: TrunkBody, hold_s: float = 1.0, gains: ReplayGains | None = None,
                         rtol: float = 1e-7, sample_dt: float = 0.002) -> TrunkReplay:
    """Simulate the optimum ``result`` (a successful TrunkLiftoffResult of the moving trunk) on the
    exact hybrid model of ``body`` with its torques as feedforward and light feedback.

    Parameters: hold_s [s] the time simulated past the optimum's end; gains the feedback's weights
    (ReplayGains, default its defaults); rtol the integrator's relative tolerance; sample_dt [s] the output
    spacing. Returns a TrunkReplay."""
    if not result.success:
        raise ValueError("replay_trunk_liftoff needs a successful lift-off")
    gains = gains or ReplayGains()
    pv, w0 = body.to_vector(), ca.DM.zeros(2)
    ph1, ph2, com = trunk_phase1(False), trunk_phase2(False), trunk_com()
    traj = result.trajectory
    one, two = traj[traj.phase == 1], traj[traj.phase == 2]
    t1, t2, phi0 = result.lead_time, result.t_final, result.phi0
    states2 = ["phi", "dphi", "theta", "dtheta", "psi", "dpsi"]

    def table(part):
        return part["t"].to_numpy(), {c: part[c].to_numpy() for c in part.columns}

    one_table, two_table = table(one), table(two)

    def ref(columns_of, t, columns):
        tt, cols = columns_of
        return np.array([np.interp(t, tt, cols[c]) for c in columns])

    x_bal = two[states2].iloc[-1].to_numpy()
    u_bal = two[["tau", "tau_h"]].iloc[-1].to_numpy()
    K = _lqr(pv, x_bal, u_bal, gains)

    def control1(t, x):
        psi_ref, dpsi_ref, tau_h_ref = ref(one_table, min(t, 0.0), ["psi", "dpsi", "tau_h"])
        fb_h = -gains.psi_kp * (x[2] - psi_ref) - gains.psi_kd * (x[3] - dpsi_ref)
        tau_ff = float(ref(two_table, t, ["tau"])[0]) if t >= 0.0 else 0.0
        return np.array([tau_ff, tau_h_ref + fb_h]), np.array([0.0, fb_h])

    def control2(t, x):
        tr = min(t, t2)
        x_ref = ref(two_table, tr, states2)
        u_ff = ref(two_table, tr, ["tau", "tau_h"]) if t <= t2 else u_bal
        err = (x - x_ref)[list(_PHASE2_FEEDBACK_STATES)]
        fb = -K @ err
        return u_ff + fb, fb

    def rhs1(t, x):
        return np.asarray(ph1(x, control1(t, x)[0], pv, w0)[0]).ravel()

    def normal(t, x):
        return float(ph1(x, control1(t, x)[0], pv, w0)[3])

    normal.terminal, normal.direction = True, -1

    def rhs2(t, x):
        return np.asarray(ph2(x, control2(t, x)[0], pv, w0)[0]).ravel()

    def touchdown(t, x):
        return x[0] - phi0 - 1e-9

    def fall(t, x):
        return x[0] + 0.6

    touchdown.terminal, touchdown.direction = True, 1
    fall.terminal, fall.direction = True, -1

    rows = []
    x1 = one[["theta", "dtheta", "psi", "dpsi"]].iloc[0].to_numpy()
    t_end = t2 + hold_s
    run1 = solve_ivp(rhs1, (-t1, t_end), x1, method="DOP853", rtol=rtol, atol=rtol * 1e-2,
                     events=normal, dense_output=True, max_step=0.01)
    t_lift = float(run1.t[-1]) if run1.status == 1 else float("nan")
    for t in np.arange(-t1, run1.t[-1], sample_dt):
        x = run1.sol(t)
        u, fb = control1(t, x)
        rows.append([t, 1, phi0, 0.0, *x, *u, *fb])
    ended = "casters never left"
    if run1.status == 1:
        xa = run1.y[:, -1]
        x2 = np.array([phi0, 0.0, xa[0], xa[1], xa[2], xa[3]])
        run2 = solve_ivp(rhs2, (t_lift, t_end), x2, method="DOP853", rtol=rtol, atol=rtol * 1e-2,
                         events=[touchdown, fall], dense_output=True, max_step=0.01)
        ended = "hold" if run2.status == 0 else ("touchdown" if run2.t_events[0].size else "fall")
        times = np.append(np.arange(t_lift, run2.t[-1], sample_dt), run2.t[-1])
        for t in times:
            x = run2.sol(t)
            u, fb = control2(t, x)
            rows.append([t, 2, *x, *u, *fb])
    frame = pd.DataFrame(rows, columns=["t", "phase", *states2, "tau", "tau_h", "tau_feedback", "tau_h_feedback"])
    frame["com_x"] = [float(com(r.phi, r.psi, pv)[0]) for r in frame.itertuples()]
    frame = frame[list(REPLAY_COLUMNS)]
    within = frame[frame.t <= t2]
    on_wheels = within[within.phase == 2]
    phi_err = np.abs(on_wheels.phi - np.interp(on_wheels.t, two.t, two.phi)).max() if len(on_wheels) else np.inf
    t_opt = np.concatenate([one.t.to_numpy(), two.t.to_numpy()])
    psi_opt = np.concatenate([one.psi.to_numpy(), two.psi.to_numpy()])
    psi_err = float(np.abs(within.psi - np.interp(within.t, t_opt, psi_opt)).max())
    rms = float(np.sqrt(np.mean(within.tau ** 2 + within.tau_h ** 2)))
    rms_fb = float(np.sqrt(np.mean(within.tau_feedback ** 2 + within.tau_h_feedback ** 2)))
    return TrunkReplay(trajectory=frame, liftoff_time=t_lift, ended=ended, final=frame.iloc[-1].to_dict(),
                       max_phi_error=float(phi_err), max_psi_error=psi_err,
                       feedback_share=rms_fb / max(rms, 1e-12))


PATH_TOLERANCES = {"torque": 0.05, "hip_torque": 0.05, "psi_low": 0.01, "psi_high": 0.01, "phi": 1e-6}
"""How far the replay may pass each of the optimum's path bounds: the torques as a fraction of their
bound [-] (the replay's feedback adds to the optimum's torques, which may sit on their bounds), the
trunk's range and the frame's φ ≤ φ0 on the rear wheels in rad."""


def trunk_path_excess(replay: TrunkReplay, result) -> tuple[dict, list]:
    """(excess, failed) of the trunk lift-off ``result`` replayed as ``replay``, on its dense samples up
    to the optimum's end: the worst excess over each path bound the OCP imposes at its collocation
    points — torque (|τ| over torque_max [N·m]), hip_torque (|τ_h| over hip_torque_max [N·m]), psi_low
    (ψ below ψ_min − backrest_travel [rad], as far as the cushion lets the trunk press), psi_high (ψ above
    ψ_max [rad]) and phi (φ above φ0 on the rear wheels [rad]) — and the names of those past
    PATH_TOLERANCES (a bound the problem does not set is not checked)."""
    within = replay.trajectory[replay.trajectory["t"] <= result.t_final]
    limits, options = result.limits, result.options
    lifted = within[within["phase"] == 2]
    excess = {"psi_low": float((limits["psi_min"] - options["backrest_travel"] - within["psi"]).max()),
              "psi_high": float((within["psi"] - limits["psi_max"]).max()),
              "phi": float((lifted["phi"] - result.phi0).max()) if len(lifted) else np.inf}
    scale = {"psi_low": 1.0, "psi_high": 1.0, "phi": 1.0}
    if options.get("torque_max") is not None:
        excess["torque"] = float(within["tau"].abs().max() - options["torque_max"])
        scale["torque"] = options["torque_max"]
    if not options.get("locked"):
        excess["hip_torque"] = float(within["tau_h"].abs().max() - limits["hip_torque_max"])
        scale["hip_torque"] = limits["hip_torque_max"]
    failed = [name for name, value in excess.items() if not value <= PATH_TOLERANCES[name] * scale[name]]
    return excess, failed
