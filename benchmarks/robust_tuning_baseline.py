"""Baseline: one K for S users (mean effort) as one plain CasADi Opti script (MX, Hermite–Simpson).

The same problem as wheeliekit's RobustTuningProblem with the mean objective: each user's closed
loop τ = −K·(φ, φ̇, θ̇) collocated on [0, horizon] from its own φ0 at rest, φ ≤ φ0 at the nodes and
midpoints, |φ|, |φ̇|, |θ̇| inside the settling box at the nodes and midpoints from settle_time on, one K
shared by all; minimise the mean over users of ∫τ² (Simpson). Same model function, mesh, start and
solver settings; written the way a user would write it from the CasADi documentation.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from wheeliekit.models.wheelie import phase2


def solve_with_opti(bodies, K0, starts, N: int = 100, horizon: float = 5.0, settle_time: float = 4.0,
                    phi_tol: float = 0.01, dphi_tol: float = 0.02, dtheta_tol: float = 0.1) -> dict:
    """``starts``: each user's initial guess for its states, an (N + 1) × 4 array (φ, φ̇, θ, θ̇)."""
    built = time.perf_counter()
    opti = ca.Opti()
    f = phase2()
    K = opti.variable(3)
    h = horizon / N
    box = ca.DM([phi_tol, dphi_tol, dtheta_tol])
    efforts = []
    for body, start in zip(bodies, starts):
        X = opti.variable(4, N + 1)
        p = body.to_vector()

        def tau(x):
            return -(K[0] * x[0] + K[1] * x[1] + K[2] * x[3])

        def rhs(x):
            return f(x, tau(x), p, ca.DM.zeros(2))

        J = 0
        for k in range(N):
            fk, fk1 = rhs(X[:, k]), rhs(X[:, k + 1])
            xm = 0.5 * (X[:, k] + X[:, k + 1]) + h / 8 * (fk - fk1)
            opti.subject_to(X[:, k + 1] == X[:, k] + h / 6 * (fk + 4 * rhs(xm) + fk1))
            opti.subject_to(xm[0] <= body.phi0)
            if (k + 0.5) * h >= settle_time - 1e-12:
                opti.subject_to(opti.bounded(-box, ca.vertcat(xm[0], xm[1], xm[3]), box))
            if (k + 1) * h >= settle_time - 1e-12:
                opti.subject_to(opti.bounded(-box, ca.vertcat(X[0, k + 1], X[1, k + 1], X[3, k + 1]), box))
            J += h / 6 * (tau(X[:, k]) ** 2 + 4 * tau(xm) ** 2 + tau(X[:, k + 1]) ** 2)
        opti.subject_to(X[:, 0] == ca.vertcat(body.phi0, 0, 0, 0))
        opti.subject_to(X[0, :] <= body.phi0)
        opti.set_initial(X, np.asarray(start).T)
        efforts.append(J)
    J_mean = sum(efforts) / len(efforts)
    opti.minimize(J_mean)
    opti.set_initial(K, K0)
    opti.solver("ipopt", {"print_time": False},
                {"print_level": 0, "sb": "yes", "tol": 1e-8, "max_iter": 3000})
    start = time.perf_counter()
    sol = opti.solve()
    done = time.perf_counter()
    return {"K": np.asarray(sol.value(K)).ravel(), "J_mean": float(sol.value(J_mean)),
            "J": np.array([float(sol.value(J)) for J in efforts]),
            "iterations": int(sol.stats()["iter_count"]), "build_s": start - built,
            "solve_s": done - start, "total_s": done - built}
