"""Sliding-mode control on the reduced, two-dimensional model (seed 001 §5.4, eqs 5.57–5.97).

Both motors get the same voltage V_a along the surface (eq 5.57): the model keeps (v, θ̇3, θ3)
(Freerun drops v) with the column sum of B. Integral action is added for Freerun (θ3) and Joystick
(v) (eq 5.86). The surface comes from the regular form (QR, eqs 5.59–5.64) and the linear-quadratic
method (eqs 5.71–5.79); u = u_ω + u_eq + u_un (eq 5.58) with u_eq = −(SB)⁻¹SA·x̂ (eq 5.81) and the
boundary layer u_un = −ρ·sgn(SB)·σ/(|σ| + ε) (eq 5.83). The turning rate ω is left to the LQR's
PI of the same mode (§5.4).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import qr, solve_continuous_are

from wheeliekit.control.design import LinearController, back_calculation
from wheeliekit.control.modes import Mode

# Reduced state per mode, as indices of x = (v, ω, θ̇3, θ3), and the integrated one (eq 5.86).
REDUCED = {"freerun": ((2, 3), (3,)), "indoor": ((0, 2, 3), ()), "joystick": ((0, 2, 3), (0,))}
# LQ weights on the reduced, augmented state (eqs 5.77, 5.89, 5.95).
SMC_Q = {"freerun": (1.0, 100.0, 100.0), "indoor": (1.0, 1.0, 100.0), "joystick": (1.0, 1.0, 100.0, 100.0)}


def regular_form(A, B) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orthogonal T_r with T_r·B = [0; B2] (QR factorisation), and T_r A T_rᵀ, T_r B (eq 5.62)."""
    m = B.shape[1]
    Qf, _ = qr(B)
    T = np.vstack([Qf[:, m:].T, Qf[:, :m].T])
    return T, T @ A @ T.T, T @ B


def lq_surface(A, B, Q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S, M, T_r): the surface S = [M  I]·T_r minimising ½∫xᵀQx on the surface (eqs 5.65–5.79) for the
    (reduced, augmented) model ẋ = ``A``·x + ``B``·u and the weights ``Q``."""
    n, m = B.shape
    T, Az, _ = regular_form(A, B)
    A11, A12 = Az[: n - m, : n - m], Az[: n - m, n - m:]
    Qz = T @ np.asarray(Q) @ T.T
    Q11, Q12, Q22 = Qz[: n - m, : n - m], Qz[: n - m, n - m:], Qz[n - m:, n - m:]
    Q22_inv_Q21 = np.linalg.solve(Q22, Q12.T)
    Q_hat = Q11 - Q12 @ Q22_inv_Q21  # eq 5.76
    P = solve_continuous_are(A11 - A12 @ Q22_inv_Q21, A12, Q_hat, Q22)
    M = np.linalg.solve(Q22, A12.T @ P + Q12.T)
    return np.hstack([M, np.eye(m)]) @ T, M, T


class ReducedSurfaceLaw:
    """What the continuous and the discrete sliding mode share: the surface σ = S·x̂ over the mode's
    reduced states and their integrators, and u_ω from the LQR's ω column and ω integrator."""

    @property
    def n_integrators(self) -> int:
        """How many integrators the law carries: the reduced one (if any), then ω's."""
        return len(self.integrated) + 1

    def _omega_gains(self):
        states, outputs = self.omega.mode.states, self.omega.mode.outputs
        return self.omega.K[:, states.index(1)], self.omega.Ki[:, outputs.index(1)]

    def _xa(self, x, z) -> np.ndarray:
        return np.append(np.asarray(x, float)[list(self.reduced)], np.asarray(z, float)[: len(self.integrated)])

    def sigma(self, x, z) -> float:
        """The sliding variable σ = S·x̂ for the full state x = (v, ω, θ̇3, θ3) and the integrators z."""
        return float(self.S @ self._xa(x, z))


@dataclass(frozen=True)
class SlidingModeController(ReducedSurfaceLaw):
    """u = u_ω + u_eq + u_un for one mode; integrators: the mode's reduced one (if any), then ω's."""

    mode: Mode
    """The operating mode (its integrated outputs order the references r)."""
    S: np.ndarray
    """The surface σ = S·x̂ over the reduced, augmented state (eqs 5.65–5.79)."""
    K_eq: np.ndarray
    """u_eq = K_eq · x̂ (eq 5.81), the same for both motors [V per unit of x̂]."""
    reduced: tuple[int, ...]
    """Indices into x = (v, ω, θ̇3, θ3) of the reduced states (REDUCED, eq 5.57)."""
    integrated: tuple[int, ...]
    """Indices into x of the reduced outputs whose error is integrated (eq 5.86; none for Indoor)."""
    omega: LinearController
    """The LQR whose ω column and ω integrator give u_ω."""
    rho: float = 24.0
    """ρ of the boundary layer u_un = −ρ·sgn(SB)·σ/(|σ| + ε) (eq 5.83) [V]."""
    eps: float = 0.01
    """ε of the boundary layer, in units of σ."""
    SB_sign: float = 1.0
    """sgn(SB) of eq 5.83 (±1)."""
    u_max: float = 24.0
    """Saturation of each motor voltage [V]."""
    Ts: float | None = None
    """Sampling period [s] when the continuous design is run sampled (ZOH); None for continuous time."""
    meta: dict = field(default_factory=dict)
    """The design's numbers (M, T_r, SB, the sliding poles [1/s]) and, when sampled, a note."""

    def output(self, x, r, z):
        """(saturated u, unsaturated u) [V] for x = (v, ω, θ̇3, θ3), references r, integrators z:
        u = u_ω + u_eq + u_un (eq 5.58)."""
        xa = self._xa(x, z)
        s = float(self.S @ xa)
        common = float(self.K_eq @ xa) - self.rho * self.SB_sign * s / (abs(s) + self.eps)
        k_w, ki_w = self._omega_gains()
        u = common - (k_w * x[1] + ki_w * z[-1])
        return np.clip(u, -self.u_max, self.u_max), u

    def integrator_rate(self, x, r, z, u_sat, u_raw):
        """Integrators of the reduced output(s) and of ω: ξ̇ = r − y, with back-calculation, for the state
        ``x`` = (v, ω, θ̇3, θ3), the references r (their units), the integrators ``z`` (unused here) and the
        saturated and unsaturated voltages ``u_sat``, ``u_raw`` [V] of ``output``."""
        refs = np.asarray(r)
        rates = [refs[self.mode.outputs.index(i)] - x[i] for i in self.integrated]
        return np.array(rates + [refs[self.mode.outputs.index(1)] - x[1]]) + back_calculation(
            self.Ki_matrix(), u_raw, u_sat)

    def to_dict(self) -> dict:
        """The law as plain values for JSON: mode, Ts [s], u_max [V], the surface S, u_eq's gains, the surface's
        states, ρ [V], ε, ω's gains, K and Ki, and the sliding poles as [real, imaginary] pairs."""
        k_w, ki_w = self._omega_gains()
        return {"kind": "smc", "mode": self.mode.name, "Ts": self.Ts, "u_max": self.u_max,
                "surface": self.S.ravel().tolist(), "equivalent_control": self.K_eq.ravel().tolist(),
                "surface_states": [_NAMES[i] for i in self.reduced] + [f"xi_{_NAMES[i]}" for i in self.integrated],
                "rho": self.rho, "eps": self.eps, "K_omega": k_w.tolist(), "Ki_omega": ki_w.tolist(),
                "K": self.K_matrix().tolist(), "Ki": self.Ki_matrix().tolist(),
                "poles": [[float(p.real), float(p.imag)] for p in self.meta.get("sliding_poles", [])]}

    def K_matrix(self) -> np.ndarray:
        """The linear part as −K·x over the mode's states (both rows share u_eq; ω from the LQR)."""
        K = np.zeros((2, len(self.mode.states)))
        k_w, _ = self._omega_gains()
        for j, s in enumerate(self.mode.states):
            if s in self.reduced:
                K[:, j] = -self.K_eq[self.reduced.index(s)]
            if s == 1:
                K[:, j] += k_w
        return K

    def Ki_matrix(self) -> np.ndarray:
        """Ki of u = −(K·x + Ki·ξ) (V per unit of each integrator): the reduced integrator's column
        from u_eq, ω's from the LQR."""
        _, ki_w = self._omega_gains()
        cols = [-np.full(2, self.K_eq[len(self.reduced) + i]) for i in range(len(self.integrated))]
        return np.column_stack(cols + [ki_w])


_NAMES = ("v", "omega", "dtheta3", "theta3")


def reduced_model(A, B) -> tuple[np.ndarray, np.ndarray]:
    """Eq 5.57: (v, θ̇3, θ3) with V_a1 = V_a2 = V_a, from the full (A, B) of eq 4.63."""
    keep = [0, 2, 3]
    return np.asarray(A)[np.ix_(keep, keep)], np.asarray(B)[keep, :].sum(axis=1, keepdims=True)


def design_smc(A, B, mode: Mode, omega_lqr: LinearController, Q=None, rho: float = 24.0,
               eps: float = 0.01, reduced_AB=None) -> SlidingModeController:
    """Sliding-mode controller of eqs 5.57–5.97 for the full linear model (x, u as eq 4.62);
    ``reduced_AB`` overrides eq 5.57's reduced (A, B) in (v, θ̇3, θ3), e.g. the printed one.

    ``A``, ``B``: the linear model of eq 4.63 (u the two motor voltages [V]); ``mode``: the operating mode;
    ``omega_lqr``: the LQR of the same mode whose ω column and ω integrator give u_ω; ``Q``: the LQ weights of the
    surface on the reduced, augmented state (default SMC_Q, eqs 5.77/5.89/5.95); ``rho`` [V] and ``eps`` (in
    units of σ): ρ and ε of the boundary layer (eq 5.83). Returns a SlidingModeController (continuous time)."""
    reduced, integrated = REDUCED[mode.name]
    A3, B3 = reduced_model(A, B) if reduced_AB is None else map(np.asarray, reduced_AB)
    B3 = B3.reshape(3, 1)
    keep = [[0, 2, 3].index(i) for i in reduced]
    Ar, Br = A3[np.ix_(keep, keep)], B3[keep, :]
    if integrated:
        C = np.array([[1.0 if s == i else 0.0 for s in reduced] for i in integrated])
        n, k = len(reduced), len(integrated)
        Ar = np.block([[Ar, np.zeros((n, k))], [-C, np.zeros((k, k))]])
        Br = np.vstack([Br, np.zeros((k, 1))])
    Q = np.diag(SMC_Q[mode.name]) if Q is None else np.asarray(Q)
    S, M, T = lq_surface(Ar, Br, Q)
    SB = (S @ Br).item()
    K_eq = -(S @ Ar) / SB  # eq 5.81
    sliding = np.linalg.eigvals(Ar + Br @ K_eq)  # n − 1 sliding poles and one at 0
    return SlidingModeController(mode, S.ravel(), K_eq.ravel(), tuple(reduced), tuple(integrated),
                                 omega_lqr, rho, eps, float(np.sign(SB)), meta={
                                     "M": M.ravel().tolist(), "T_r": T.tolist(), "SB": SB,
                                     "sliding_poles": sorted(sliding, key=lambda p: p.real)[:-1]})
