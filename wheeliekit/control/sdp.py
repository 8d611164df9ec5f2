"""One way to solve the package's semidefinite programs (cvxpy): Clarabel, then SCS."""

from __future__ import annotations

import warnings

SCS_MAX_ITERS = 1000  # the fallback solver's budget: an inaccurate answer fails the NumPy checks anyway


def solve_sdp(problem) -> bool:
    """Solve with Clarabel, falling back to SCS; True if a (possibly inaccurate) optimum came back.

    Callers check what they use independently (eigenvalues in NumPy), so cvxpy's "may be
    inaccurate" warning is silenced here."""
    import cvxpy as cp
    for solver, options in ((cp.CLARABEL, {}), (cp.SCS, {"max_iters": SCS_MAX_ITERS})):
        try:
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                problem.solve(solver=solver, **options)
        except BaseException:  # noqa: B036 — Clarabel panics (a Rust PanicException) on bad conditioning
            continue
        if problem.status in ("optimal", "optimal_inaccurate"):
            return True
        if problem.status in ("infeasible", "unbounded"):
            return False  # a conclusive answer: no need to ask the slower solver
    return False
