"""Jacobian linearisation of any CasADi model f(x, u, p, w) at an operating point."""

from __future__ import annotations

import casadi as ca
import numpy as np


def linearise(model: ca.Function, x0, u0, p, w0=None) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) = (∂f/∂x, ∂f/∂u) of the CasADi ``model`` f(x, u, p, w) at (x0, u0) for the parameter vector p and
    the inputs ``w0`` (default zeros), in the model's units."""
    nx, nu = model.size1_in(0), model.size1_in(1)
    x, u = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
    w0 = np.zeros(model.size1_in(3)) if w0 is None else w0
    f = model(x, u, p, w0)
    jac = ca.Function("linearisation", [x, u], [ca.jacobian(f, x), ca.jacobian(f, u)])
    A, B = jac(x0, u0)
    return np.asarray(A), np.asarray(B)
