"""Baseline P: the nominal lift-off as the plain CasADi Opti script a new user writes, as a process.

`write_script(path)` writes a standalone script — it imports only CasADi and NumPy, builds the
Hermite–Simpson N = 100 problem with Opti (``opti_baseline.opti_problem``, copied in as source),
solves it with IPOPT and prints J — the way the CasADi documentation teaches. The chair's equations
of motion are wheeliekit's phase-2 function, written into the script serialised (a user would type
the same expressions; building them costs microseconds).
"""

from __future__ import annotations

import inspect
from pathlib import Path

from opti_baseline import opti_problem

HEADER = "import casadi as ca\nimport numpy as np\n\n\n"
MAIN = """

f = ca.Function.deserialize({model!r})
opti, J = opti_problem(f, ca.DM({params!r}), {phi0!r})
sol = opti.solve()
print("J =", float(sol.value(J)))
"""


def write_script(path: Path) -> Path:
    """Write the plain Opti script of the nominal lift-off to `path`; returns the path."""
    from wheeliekit.models import compose
    from wheeliekit.models.wheelie import phase2
    from wheeliekit.params import preset

    body = compose(preset())
    path.write_text(HEADER + inspect.getsource(opti_problem) + MAIN.format(
        model=phase2().serialize(), params=[float(v) for v in body.to_vector()], phi0=float(body.phi0)))
    return path
