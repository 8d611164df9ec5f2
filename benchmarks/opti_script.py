"""Baseline P: the nominal lift-off as the plain CasADi Opti script a new user writes, as a process.

`write_script(path)` writes a standalone script — it imports only CasADi and NumPy, builds the
Hermite–Simpson N = 100 problem with Opti, solves it with IPOPT and prints J — the way the CasADi
documentation teaches. The chair's equations of motion are wheeliekit's phase-2 function, written
into the script serialised (a user would type the same expressions; building them costs microseconds).
"""

from __future__ import annotations

from pathlib import Path

SCRIPT = '''\
import casadi as ca
import numpy as np

f = ca.Function.deserialize({model!r})
p = ca.DM({params!r})
phi0, N, tf_max, tf_min = {phi0!r}, 100, 5.0, 0.5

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
opti.solver("ipopt", {{"print_time": False}}, {{"print_level": 0, "sb": "yes", "tol": 1e-8}})
sol = opti.solve()
print("J =", float(sol.value(J)))
'''


def write_script(path: Path) -> Path:
    """Write the plain Opti script of the nominal lift-off to `path`; returns the path."""
    from wheeliekit.models import compose
    from wheeliekit.models.wheelie import phase2
    from wheeliekit.params import preset

    body = compose(preset())
    path.write_text(SCRIPT.format(model=phase2().serialize(), params=[float(v) for v in body.to_vector()],
                                  phi0=float(body.phi0)))
    return path
