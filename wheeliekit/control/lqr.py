"""Continuous LQR (SciPy's Riccati solver) with python-control's convention u = −K·x."""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_continuous_are


def lqr(A, B, Q, R) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(K, S, closed-loop poles) minimising ∫ xᵀQx + uᵀRu for ẋ = Ax + Bu: ``A``, ``B`` the model, ``Q``, ``R``
    the weights of the state and the input; K the gain of u = −K·x (input units per state unit), S the Riccati
    solution."""
    A, B = np.atleast_2d(A), np.atleast_2d(B)
    Q, R = np.atleast_2d(Q), np.atleast_2d(R)
    S = solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ S)
    return K, S, np.linalg.eigvals(A - B @ K)


def bryson(limits) -> np.ndarray:
    """Bryson's rule: diag(1 / limit²) for the largest acceptable values ``limits`` (each in its variable's unit),
    so that a variable at its limit costs 1."""
    return np.diag(1.0 / np.asarray(limits, float) ** 2)
