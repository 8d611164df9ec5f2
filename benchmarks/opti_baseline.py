"""Baseline: the nominal lift-off OCP as one plain CasADi Opti script (MX, Hermite–Simpson).

Same model function, mesh, bounds and solver as wheeliekit's LiftoffProblem, written the way a
new user would write it from the CasADi documentation.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np


def opti_problem(f, p, phi0, N=100, tf_max=5.0, tf_min=0.5):
    """The Opti problem of the lift-off with phase-2 model ``f`` at parameters ``p``: (opti, J)."""
    opti = ca.Opti()
    X, U, Um = opti.variable(4, N + 1), opti.variable(1, N + 1), opti.variable(1, N)
    tf = opti.variable()

    def rhs(x, u):
        return f(x, u, p, ca.DM.zeros(2))

    h, J = tf / N, 0
    for k in range(N):
        fk, fk1 = rhs(X[:, k], U[k]), rhs(X[:, k + 1], U[k + 1])
        xm = 0.5 * (X[:, k] + X[:, k + 1]) + h / 8 * (fk - fk1)
        opti.subject_to(X[:, k + 1] == X[:, k] + h / 6 * (fk + 4 * rhs(xm, Um[k]) + fk1))
        opti.subject_to(xm[0] <= phi0)
        J += h / 6 * (U[k] ** 2 + 4 * Um[k] ** 2 + U[k + 1] ** 2)
    opti.subject_to(X[:, 0] == ca.vertcat(phi0, 0, 0, 0))
    opti.subject_to(ca.vertcat(X[0, N], X[1, N], X[3, N]) == 0)
    opti.subject_to(X[0, :] <= phi0)
    opti.subject_to(opti.bounded(tf_min, tf, tf_max))
    opti.minimize(J)
    t = np.linspace(0, tf_max, N + 1)
    opti.set_initial(X[0, :], phi0 * np.exp(-4 * t))
    opti.set_initial(X[1, :], -4 * phi0 * np.exp(-4 * t))
    opti.set_initial(tf, tf_max)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-8})
    return opti, J


def solve_with_opti(body, N: int = 100, tf_max: float = 5.0, tf_min: float = 0.5) -> dict:
    """Build and solve the Opti problem for ``body``: J, the solve's and the whole run's seconds."""
    from wheeliekit.models.wheelie import phase2

    built = time.perf_counter()
    opti, J = opti_problem(phase2(), body.to_vector(), body.phi0, N, tf_max, tf_min)
    start = time.perf_counter()
    sol = opti.solve()
    done = time.perf_counter()
    return {"J": float(sol.value(J)), "solve_s": done - start, "total_s": done - built}
