"""State-feedback laws τ = −K·(y − y_r) (seed 000 eq 57, paper eq 7 and Fig. 2)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class StateFeedback:
    """τ = sat(−K·(y − y_r)) with y = C·x; K in N·m per unit of y; optional |τ| ≤ torque_max.

    For the wheelie y = (φ, φ̇, θ̇) and y_r = (0, 0, θ̇_r) (paper eqs 8–9).
    """

    K: np.ndarray
    """Gains, one per entry of y [N·m per unit of y: N·m/rad, N·m·s/rad, N·m·s/rad for the wheelie]."""
    outputs: tuple[int, ...] = (0, 1, 3)
    """Indices into x = (φ, φ̇, θ, θ̇) of the fed-back outputs y."""
    reference_output: int = 2
    """Which entry of y the scalar reference r sets (for the wheelie θ̇, r = θ̇_r [rad/s])."""
    torque_max: float | None = None
    """Saturation |τ| ≤ torque_max [N·m]; None: unsaturated."""
    name: str = "state feedback"
    """The law's name in tables and reports (``paper``, ``lqr``, …)."""
    meta: dict = field(default_factory=dict)
    """Where the gains come from (source, design limits, poles), in to_dict."""

    def __call__(self, t: float, x: np.ndarray, r: float = 0.0) -> float:
        y = np.asarray(x, float)[list(self.outputs)]
        y_ref = np.zeros_like(y)
        y_ref[self.reference_output] = r
        tau = -float(np.dot(self.K, y - y_ref))
        if self.torque_max is not None:
            tau = float(np.clip(tau, -self.torque_max, self.torque_max))
        return tau

    def expression(self, x, r, K=None, torque_max=None):
        """The same law as a CasADi expression of x and r, for compiled simulation. K (one entry
        per output) and torque_max (N·m; inf for none) may be symbols; by default this law's own."""
        import casadi as ca

        K = ca.DM(self.K) if K is None else K
        y = ca.vertcat(*[x[i] for i in self.outputs])
        unit = np.zeros(len(self.outputs))
        unit[self.reference_output] = 1.0
        tau = -ca.dot(K, y - r * ca.DM(unit))
        limit = self.torque_max if torque_max is None else torque_max
        if limit is None:
            return tau
        return ca.fmin(ca.fmax(tau, -limit), limit)

    def with_saturation(self, torque_max: float | None) -> "StateFeedback":
        """The same law with |τ| ≤ torque_max [N·m] (None: unsaturated)."""
        return StateFeedback(self.K, self.outputs, self.reference_output, torque_max, self.name,
                             self.meta)

    def to_dict(self) -> dict:
        """The law as plain values for JSON: its name, K, torque_max [N·m] (None: unsaturated) and meta."""
        return {"name": self.name, "K": [float(k) for k in self.K], "torque_max": self.torque_max,
                **self.meta}
