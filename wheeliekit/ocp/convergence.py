"""Mesh-convergence report: J at N and 2N intervals for each transcription."""

from __future__ import annotations

import pandas as pd

from wheeliekit.models import WheelieBody
from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem

CONVERGENCE_COLUMNS = {
    "method": ("-", "transcription"), "nodes": ("-", "mesh intervals N"),
    "J": ("N²·s", "minimum effort"), "peak_torque": ("N·m", "largest |τ|"),
    "rel_change": ("-", "J(2N)/J(N) − 1 on the 2N row"), "solve_time_s": ("s", "IPOPT wall time"),
    "status": ("-", "IPOPT status"),
}


def mesh_convergence(body: WheelieBody, nodes: int = 50,
                     methods=("trapezoidal", "hermite-simpson", "radau"),
                     base: LiftoffOptions | None = None) -> pd.DataFrame:
    """The lift-off of ``body`` solved at N = ``nodes`` and 2N intervals [-] for each
    transcription of ``methods``, the other options from ``base`` (LiftoffOptions;
    default its defaults). Returns one row per method and mesh (CONVERGENCE_COLUMNS: J
    [N²·s], peak_torque [N·m], solve_time_s [s]); the 2N row carries the relative change
    of J."""
    base = base or LiftoffOptions()
    rows = []
    for method in methods:
        previous = None
        for n in (nodes, 2 * nodes):
            options = base.model_copy(update={"method": method, "nodes": n})
            r = LiftoffProblem(options).solve(body)
            rows.append({"method": method, "nodes": n, "J": r.J, "peak_torque": r.peak_torque,
                         "rel_change": (r.J / previous - 1.0) if previous else float("nan"),
                         "solve_time_s": r.solve_time_s, "status": r.status})
            previous = r.J
    return pd.DataFrame(rows, columns=list(CONVERGENCE_COLUMNS))
