"""Controllers of the wheelie (seed 000): the paper's tuned gains and an LQR baseline."""

from __future__ import annotations

import numpy as np

from wheeliekit.control.linearise import linearise
from wheeliekit.control.lqr import bryson, lqr
from wheeliekit.control.state_feedback import StateFeedback
from wheeliekit.models import WheelieBody
from wheeliekit.models.wheelie import phase2

PAPER_K = np.array([-346.42, -105.44, -7.6063])  # paper §3.2, x = (φ, φ̇, θ̇), N·m per unit
# Bryson limits of the LQR baseline: φ 0.5 rad, φ̇ 1 rad/s, θ̇ 12 rad/s; τ 90 N·m (the peak of
# §5.2). Chosen so the rise costs about what the paper's gains cost (docs/explanations/closed-loop.md, "LQR baseline").
LQR_LIMITS = (0.5, 1.0, 12.0)
LQR_TORQUE_LIMIT = 90.0


def paper_gains(torque_max: float | None = None) -> StateFeedback:
    """The gains of paper §3.2 (PAPER_K over y = (φ, φ̇, θ̇), N·m per unit), tuned there by optimal control for the
    nominal user; the law saturated at |τ| ≤ ``torque_max`` [N·m] (None: unsaturated). Returns a StateFeedback."""
    return StateFeedback(PAPER_K.copy(), torque_max=torque_max, name="paper",
                         meta={"source": "seed 000 paper §3.2"})


def reduced_linear_model(body: WheelieBody) -> tuple[np.ndarray, np.ndarray]:
    """Phase 2 (eqs 34/38) of ``body`` (a composed WheelieBody) linearised at the upright equilibrium, in
    y = (φ, φ̇, θ̇) (θ does not enter): (A, B), the input τ [N·m]."""
    A, B = linearise(phase2(), np.zeros(4), 0.0, body.to_vector())
    keep = [0, 1, 3]
    return A[np.ix_(keep, keep)], B[keep, :]


def wheelie_lqr(body: WheelieBody, limits=LQR_LIMITS, torque_limit: float = LQR_TORQUE_LIMIT,
                torque_max: float | None = None) -> StateFeedback:
    """LQR on the linearised phase 2 of ``body`` (``reduced_linear_model``) with Bryson weights: ``limits`` on
    y = (φ, φ̇, θ̇) [rad, rad/s, rad/s] (default LQR_LIMITS) and ``torque_limit`` [N·m] on τ (default 90 N·m, the
    peak of §5.2); the law saturated at |τ| ≤ ``torque_max`` [N·m] (None: unsaturated). Returns a StateFeedback
    named ``lqr``, K in N·m per unit of y."""
    A, B = reduced_linear_model(body)
    K, _, poles = lqr(A, B, bryson(limits), bryson([torque_limit]))
    return StateFeedback(K.ravel(), torque_max=torque_max, name="lqr",
                         meta={"limits": list(limits), "torque_limit": torque_limit,
                               "poles_real": [float(p.real) for p in poles],
                               "poles_imag": [float(p.imag) for p in poles]})
