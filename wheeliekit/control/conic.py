"""Linear matrix inequalities assembled directly as conic problems (NumPy), solved by Clarabel.

An ``Affine`` is a matrix expression c₀ + Σₖ xₖ·cₖ in a problem's scalar variables, stored as one
array ``coef`` of shape (..., 1 + N, rows, cols) — leading axes batch many such matrices (one LMI
per system of a family) — so building an LMI is a few batched matrix products, never a
modelling-language expression tree. ``solve_lmis`` symmetrises each PSD expression, takes its
scaled triangle (Clarabel: upper, by columns; SCS: lower, by columns; off-diagonals × √2) and
solves min cᵀx with Clarabel (SCS only if Clarabel cannot run). The data are laid out as cvxpy
lays them out for the same problem (variable order, triangle order and arithmetic), so the solver
sees what it saw when cvxpy built it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp

SCS_MAX_ITERS = 1000  # the fallback solver's budget: an inaccurate answer fails the NumPy checks anyway
SCS_EPS = 1e-5  # SCS's tolerances as cvxpy sets them


class Affine:
    """c₀ + Σₖ xₖ·cₖ; ``coef[..., 0, :, :]`` is c₀. Constants (NumPy arrays) multiply from either side."""

    __array_ufunc__ = None  # ndarray @ Affine defers to Affine.__rmatmul__
    __slots__ = ("coef",)

    def __init__(self, coef: np.ndarray):
        self.coef = coef

    @property
    def shape(self):
        return self.coef.shape[-2:]

    def lift(self, value) -> np.ndarray:
        """A constant (broadcast to this shape if scalar) as a coefficient array."""
        value = np.asarray(value, float)
        value = np.broadcast_to(value, self.shape) if value.ndim < 2 else value
        out = np.zeros(value.shape[:-2] + (self.coef.shape[-3],) + value.shape[-2:])
        out[..., 0, :, :] = value
        return out

    def __add__(self, other):
        return Affine(self.coef + (other.coef if isinstance(other, Affine) else self.lift(other)))

    __radd__ = __add__

    def __neg__(self):
        return Affine(-self.coef)

    def __sub__(self, other):
        return self + (-other)

    def __rsub__(self, other):
        return (-self) + other

    def __mul__(self, scalar):
        return Affine(self.coef * np.asarray(scalar, float)[..., None, None, None])

    __rmul__ = __mul__

    def __matmul__(self, M):
        return Affine(np.matmul(self.coef, np.asarray(M, float)[..., None, :, :]))

    def __rmatmul__(self, M):
        return Affine(np.matmul(np.asarray(M, float)[..., None, :, :], self.coef))

    @property
    def T(self):
        return Affine(np.swapaxes(self.coef, -1, -2))

    def __getitem__(self, rows):
        return Affine(self.coef[..., rows, :])

    def trace(self):
        return Affine(np.trace(self.coef, axis1=-2, axis2=-1)[..., None, None])

    def value(self, x: np.ndarray) -> np.ndarray:
        return self.coef[..., 0, :, :] + np.tensordot(x, self.coef[..., 1:, :, :], axes=([0], [-3]))


def bmat(blocks) -> Affine:
    """Block matrix of Affines and constants (a constant block needs its shape: pass an array)."""
    template = next(b for row in blocks for b in row if isinstance(b, Affine))
    rows = []
    for row in blocks:
        parts = [b.coef if isinstance(b, Affine) else template.lift(b) for b in row]
        batch = np.broadcast_shapes(*[p.shape[:-2] for p in parts])
        rows.append(np.concatenate([np.broadcast_to(p, batch + p.shape[-2:]) for p in parts], axis=-1))
    batch = np.broadcast_shapes(*[r.shape[:-2] for r in rows])
    return Affine(np.concatenate([np.broadcast_to(r, batch + r.shape[-2:]) for r in rows], axis=-2))


@lru_cache(maxsize=None)
def _basis(layout: tuple) -> tuple[np.ndarray, ...]:
    """Coefficient arrays of the variables of ``layout``: ("sym", n), ("full", r, c) or ("scalar",)."""
    sizes = [k[1] * (k[1] + 1) // 2 if k[0] == "sym" else (k[1] * k[2] if k[0] == "full" else 1) for k in layout]
    total, offset, out = sum(sizes), 1, []
    for kind, size in zip(layout, sizes):
        shape = (kind[1], kind[1]) if kind[0] == "sym" else (kind[1], kind[2]) if kind[0] == "full" else (1, 1)
        coef = np.zeros((1 + total,) + shape)
        if kind[0] == "sym":
            for k, (i, j) in enumerate(zip(*np.triu_indices(kind[1]))):
                coef[offset + k, i, j] = coef[offset + k, j, i] = 1.0
        else:  # entries by columns, as cvxpy orders them
            for k, (i, j) in enumerate((i, j) for j in range(shape[1]) for i in range(shape[0])):
                coef[offset + k, i, j] = 1.0
        coef.setflags(write=False)
        out.append(coef)
        offset += size
    return tuple(out)


def variables(*layout) -> list[Affine]:
    """The problem's variables: ("sym", n) a symmetric n×n, ("full", r, c) a matrix, ("scalar",)."""
    return [Affine(c) for c in _basis(tuple(layout))]


@lru_cache(maxsize=None)
def _triangle(n: int, solver: str):
    """(rows, cols, scale) of the scaled triangle of an n×n symmetric matrix, in the solver's order."""
    if solver == "clarabel":  # upper triangle, column by column
        pairs = [(i, j) for j in range(n) for i in range(j + 1)]
    else:  # SCS: lower triangle, column by column
        pairs = [(i, j) for j in range(n) for i in range(j, n)]
    r, c = (np.array(v) for v in zip(*pairs))
    return r, c, np.where(r == c, 0.5, 0.5 * np.sqrt(2.0))  # × (a_rc + a_cr): cvxpy's arithmetic


def _rows(expr: Affine, solver: str) -> np.ndarray:
    """(count·t, 1 + N): the scaled triangles of every symmetrised matrix of a (batched) PSD Affine."""
    n = expr.shape[0]
    coef = expr.coef.reshape((-1,) + expr.coef.shape[-3:])
    r, c, scale = _triangle(n, solver)
    tri = scale * coef[..., r, c] + scale * coef[..., c, r]  # (count, 1 + N, t)
    return np.swapaxes(tri, 1, 2).reshape(-1, coef.shape[1])


@dataclass(frozen=True)
class ConicSolution:
    """A conic solve's outcome: the variables' values (None when no optimum came back) and the status."""

    x: np.ndarray | None  # the variables' values; None when no (possibly inaccurate) optimum came back
    status: str  # in cvxpy's words: optimal, optimal_inaccurate, infeasible, ...

    @property
    def found(self) -> bool:
        return self.x is not None


CLARABEL_STATUS = {"Solved": "optimal", "AlmostSolved": "optimal_inaccurate", "PrimalInfeasible": "infeasible",
                   "DualInfeasible": "unbounded", "AlmostPrimalInfeasible": "infeasible_inaccurate",
                   "AlmostDualInfeasible": "unbounded_inaccurate", "MaxIterations": "user_limit",
                   "MaxTime": "user_limit"}
SCS_STATUS = {1: "optimal", 2: "optimal_inaccurate", -1: "unbounded", -6: "unbounded_inaccurate",
              -2: "infeasible", -7: "infeasible_inaccurate"}


def _data(objective: Affine, psd: list[Affine], nonneg: list[Affine], solver: str):
    """(c, A, b, nonneg rows, PSD sizes): s = b − A·x, s in (nonnegative orthant × PSD cones)."""
    lin = [e.coef.reshape(-1, e.coef.shape[-3], e.shape[0] * e.shape[1]) for e in nonneg]
    lin = [np.swapaxes(c, 1, 2).reshape(-1, c.shape[1]) for c in lin]
    blocks = lin + [_rows(e, solver) for e in psd]
    stacked = np.vstack(blocks)
    sizes = [e.shape[0] for e in psd for _ in range(int(np.prod(e.coef.shape[:-3], dtype=int)))]
    c = objective.coef.reshape(objective.coef.shape[-3])[1:]
    return c, sp.csc_matrix(-stacked[:, 1:]), stacked[:, 0].copy(), sum(len(b) for b in lin), sizes


def _clarabel(objective, psd, nonneg) -> ConicSolution:
    import clarabel
    c, A, b, n_lin, sizes = _data(objective, psd, nonneg, "clarabel")
    cones = ([clarabel.NonnegativeConeT(n_lin)] if n_lin else []) + [clarabel.PSDTriangleConeT(s) for s in sizes]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    result = clarabel.DefaultSolver(sp.csc_matrix((len(c), len(c))), c, A, b, cones, settings).solve()
    status = CLARABEL_STATUS.get(str(result.status), "solver_error")
    return ConicSolution(np.array(result.x) if status.startswith("optimal") else None, status)


def _scs(objective, psd, nonneg) -> ConicSolution:
    import scs
    c, A, b, n_lin, sizes = _data(objective, psd, nonneg, "scs")
    solver = scs.SCS({"A": A, "b": b, "c": c}, {"l": n_lin, "s": sizes}, verbose=False, eps_abs=SCS_EPS,
                     eps_rel=SCS_EPS, max_iters=SCS_MAX_ITERS)
    result = solver.solve()
    status = SCS_STATUS.get(result["info"]["status_val"], "solver_error")
    return ConicSolution(np.array(result["x"]) if status.startswith("optimal") else None, status)


def solve_lmis(objective: Affine, psd: list[Affine], nonneg: list[Affine] = (),
               scs_when_inconclusive: bool = False) -> ConicSolution:
    """min objective subject to every (batched) ``psd`` matrix ≽ 0 and every ``nonneg`` entry ≥ 0.

    Clarabel; SCS (bounded budget) only when Clarabel cannot run at all (it panics on some badly
    conditioned data). Clarabel's own verdict is final, inconclusive ones included: over every
    certificate of Tables 6.2–6.4 and the overview, none of the 165 SCS answers that used to follow
    them passed the NumPy checks. A design (not a certificate) may ask for SCS after an inconclusive
    Clarabel (``scs_when_inconclusive``): the robust synthesis does, and checks its gains itself.
    Callers check what they use independently (eigenvalues in NumPy)."""
    nonneg = list(nonneg)
    try:
        result = _clarabel(objective, psd, nonneg)
        if result.found or result.status in ("infeasible", "unbounded") or not scs_when_inconclusive:
            return result
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException:  # noqa: B036 — a Rust PanicException is not an Exception
        pass
    try:
        return _scs(objective, psd, nonneg)
    except Exception as exc:  # noqa: BLE001 — no answer is an answer: nothing is certified
        return ConicSolution(None, f"solver_error: {type(exc).__name__}")
