"""Linear designs with integral action (seed 001 §5.2–5.3): PI by pole placement and LQR,
continuous and discrete (ZOH), on the augmented system of eq 5.4.

Convention (python-control's): u = −(K·x_m + Ki·ξ), ξ̇ = r − C·x_m, where x_m are the mode's
fed-back states. Then K̂ = [K, Ki] is the gain of the augmented system [[A, 0], [−C, 0]].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_continuous_are, solve_discrete_are
from scipy.signal import cont2discrete, place_poles

from wheeliekit.control.modes import Mode


def augment(A, B, C) -> tuple[np.ndarray, np.ndarray]:
    """Eq 5.4: Â = [[A, 0], [−C, 0]], B̂ = [[B], [0]]."""
    n, m = A.shape[0], C.shape[0]
    Ah = np.block([[A, np.zeros((n, m))], [-C, np.zeros((m, m))]])
    return Ah, np.vstack([B, np.zeros((m, B.shape[1]))])


def zoh(A, B, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation (eq 5.22) of ẋ = ``A``·x + ``B``·u at the period ``Ts`` [s]: (Ad, Bd)."""
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(A.shape[0]), np.zeros((A.shape[0], B.shape[1]))), Ts)
    return Ad, Bd


def augment_discrete(Ad, Bd, C, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Discrete eq 5.4 for the ZOH model ``Ad``, ``Bd`` (``zoh``) with the outputs ``C`` integrated at the period
    ``Ts`` [s], ξ[k+1] = ξ[k] + Ts·(r − C·x[k]): (Â, B̂)."""
    n, m = Ad.shape[0], C.shape[0]
    Ah = np.block([[Ad, np.zeros((n, m))], [-Ts * C, np.eye(m)]])
    return Ah, np.vstack([Bd, np.zeros((m, Bd.shape[1]))])


@dataclass(frozen=True)
class LinearController:
    """u = sat(−(K·x_m + Ki·ξ)) for one mode; Ts = None for continuous time."""

    kind: str
    """The design: ``pi``, ``lqr``, ``robust``, or ``scheduled`` (one user's law of a ScheduledController)."""
    mode: Mode
    """The operating mode: its fed-back states x_m and integrated outputs."""
    K: np.ndarray
    """Gains on the fed-back states, inputs × fed-back states [V per unit of each state]."""
    Ki: np.ndarray
    """Gains on the integrators ξ, inputs × integrators [V per unit of each integrator]."""
    poles: np.ndarray
    """Closed-loop poles of the design model: s-plane [1/s], or z-plane [-] if Ts."""
    Ts: float | None = None
    """Sampling period [s]; None for continuous time."""
    u_max: float = 24.0
    """Saturation of each motor voltage, |u| ≤ u_max [V]."""
    meta: dict = field(default_factory=dict)
    """What the design records (requested poles, the diagonals of Q and R, the box, a note), in to_dict."""

    @property
    def n_integrators(self) -> int:
        """How many integrators ξ the law carries (one per integrated output of the mode)."""
        return self.Ki.shape[1]

    def output(self, x: np.ndarray, r: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(saturated u, unsaturated u) [V] for the full state x = (v, ω, θ̇3, θ3) and integrators z; the
        references ``r`` enter through the integrators only (unused here)."""
        u = -(self.K @ np.asarray(x)[list(self.mode.states)] + self.Ki @ z)
        return np.clip(u, -self.u_max, self.u_max), u

    def integrator_rate(self, x, r, z, u_sat, u_raw) -> np.ndarray:
        """ξ̇ = r − C·x + Ki⁺·(u − sat u)/T_t: back-calculation anti-windup (continuous in the state,
        so the integrator of the closed loop never meets a switching right-hand side). ``x``: the full state
        (v, ω, θ̇3, θ3); ``r``: the references of the integrated outputs (their units); ``z``: the integrators (unused
        here); ``u_sat``, ``u_raw``: the saturated and unsaturated voltages [V] of ``output``; T_t =
        ANTI_WINDUP_TIME [s]."""
        error = np.asarray(r) - np.asarray(x)[list(self.mode.outputs)]
        return error + back_calculation(self.Ki, u_raw, u_sat)

    def to_dict(self) -> dict:
        """The law as plain values for JSON: kind, mode, Ts [s], u_max [V], the fed-back states and the
        integrated outputs, K, Ki, the poles as [real, imaginary] pairs and the design's meta."""
        return {"kind": self.kind, "mode": self.mode.name, "Ts": self.Ts, "u_max": self.u_max,
                "states": self.mode.state_names(), "integrated": self.mode.output_names(),
                "K": self.K.tolist(), "Ki": self.Ki.tolist(),
                "poles": [[float(p.real), float(p.imag)] for p in self.poles], **self.meta}


ANTI_WINDUP_TIME = 0.05  # s, tracking time constant T_t of the back-calculation


def back_calculation(Ki, u_raw, u_sat) -> np.ndarray:
    """Integrator correction Ki⁺·(u_raw − u_sat)/T_t that pulls the unsaturated u back to the limit."""
    excess = np.asarray(u_raw) - np.asarray(u_sat)
    if not excess.any():
        return np.zeros(Ki.shape[1])
    return np.linalg.pinv(Ki) @ excess / ANTI_WINDUP_TIME


def _split(K_hat, n):
    return K_hat[:, :n], K_hat[:, n:]


def design_pi(A, B, mode: Mode, poles, Ts: float | None = None) -> LinearController:
    """Integral state feedback placing the augmented poles (eqs 5.13–5.21; z = e^{sTs} if Ts).

    ``A``, ``B``: the linear model of eq 4.63 (x = (v, ω, θ̇3, θ3), u = the two motor voltages [V]); ``mode``: the
    fed-back states and integrated outputs; ``poles`` [1/s]: the augmented system's, in the s-plane; ``Ts`` [s]: a
    sampling period (the design then on the ZOH model), None for continuous time. Returns a LinearController."""
    Am, Bm = _restrict(A, B, mode)
    Ah, Bh = _augmented(Am, Bm, mode, Ts)
    target = np.exp(np.asarray(poles, complex) * Ts) if Ts else np.asarray(poles, complex)
    placed = place_poles(Ah, Bh, np.real_if_close(target), method="YT")
    K, Ki = _split(placed.gain_matrix, Am.shape[0])
    return LinearController("pi", mode, K, Ki, np.linalg.eigvals(Ah - Bh @ placed.gain_matrix), Ts,
                            meta={"requested_poles": [[float(np.real(p)), float(np.imag(p))] for p in poles]})


def design_lqr(A, B, mode: Mode, Q, R, Ts: float | None = None) -> LinearController:
    """LQR on the augmented system (eq 5.37, Riccati eq 2.72; discrete: eqs 5.49–5.50).

    ``A``, ``B``: the linear model of eq 4.63 (x = (v, ω, θ̇3, θ3), u = the two motor voltages [V]); ``mode``: the
    fed-back states and integrated outputs; ``Q``: the weights of the augmented state (fed-back states, then
    integrators); ``R``: those of the two voltages; ``Ts`` [s]: a sampling period (the discrete Riccati
    equation on the ZOH model), None for continuous time. Returns a LinearController (meta: Q's and R's diagonals)."""
    Am, Bm = _restrict(A, B, mode)
    Ah, Bh = _augmented(Am, Bm, mode, Ts)
    Q, R = np.atleast_2d(Q), np.atleast_2d(R)
    if Ts:
        P = solve_discrete_are(Ah, Bh, Q, R)
        K_hat = np.linalg.solve(R + Bh.T @ P @ Bh, Bh.T @ P @ Ah)
    else:
        P = solve_continuous_are(Ah, Bh, Q, R)
        K_hat = np.linalg.solve(R, Bh.T @ P)
    K, Ki = _split(K_hat, Am.shape[0])
    return LinearController("lqr", mode, K, Ki, np.linalg.eigvals(Ah - Bh @ K_hat), Ts,
                            meta={"Q": np.diag(Q).tolist(), "R": np.diag(R).tolist()})


def _restrict(A, B, mode: Mode):
    idx = list(mode.states)
    return np.asarray(A)[np.ix_(idx, idx)], np.asarray(B)[idx, :]


def _augmented(Am, Bm, mode: Mode, Ts):
    if Ts:
        return augment_discrete(*zoh(Am, Bm, Ts), mode.C, Ts)
    return augment(Am, Bm, mode.C)
