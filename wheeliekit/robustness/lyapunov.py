"""Common quadratic Lyapunov certificates for a family of linear systems (plant-independent).

Given the closed-loop matrices Aᵢ of a parameter box (its vertices and a dense grid), Clarabel
(through cvxpy, one DPP problem per number of systems and size, ``control.lmi``) seeks P ≻ 0 with
AᵢᵀP + PAᵢ + 2αP ≼ 0 for every i, α as large as bisection finds. Because a closed loop
depends nonlinearly on physical parameters, the vertices' convex hull need not contain the grid's
systems (a linear program reports the fraction that it does); the certificate is taken over the
polytope spanned by all vertex and grid systems — a polytopic over-bound of the parameter
dependence at the grid's resolution.

Equilibria shared by every system (A·n = 0 for the same n, e.g. steady free rolling in Freerun,
where v is not controlled) are factored out: the certificate is then for the quotient dynamics,
i.e. convergence to that set of equilibria, and says so.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Callable

import cvxpy as cp
import numpy as np
import pandas as pd
from scipy.linalg import cholesky, null_space, solve_continuous_lyapunov
from scipy.optimize import linprog

from wheeliekit.control.lmi import LMIProblem, cached

# Strictness asked of the solver, relative to the largest ‖Aᵢ‖₂ of the conditioned systems, so that
# the NumPy check (≤ 0) passes despite the interior-point solver's tolerance on stiff loops.
LMI_MARGIN = 1e-5
SHARED_EQUILIBRIUM_TOL = 1e-8  # relative ‖Aᵢn‖ under which n is a shared equilibrium direction


def conditioning(systems, alpha: float = 0.0) -> np.ndarray:
    """R with RᵀR = P0, P0 the Lyapunov matrix of the mean system shifted by α: in y = R·x the
    LMIs are near I (the sliding mode's boundary layer makes the loop stiff: |λ| up to ~3000 1/s).

    ``systems``: the closed-loop matrices Aᵢ (n × n); ``alpha``: the shift α [1/s]. Returns R (n × n;
    P0 scaled to ‖P0‖₂ = 1), or the identity if the shifted mean system is not stable."""
    A0 = np.mean(systems, axis=0) + alpha * np.eye(systems[0].shape[0])
    if np.linalg.eigvals(A0).real.max() >= 0:
        return np.eye(A0.shape[0])
    P0 = solve_continuous_lyapunov(A0.T, -np.eye(A0.shape[0]))
    P0 = 0.5 * (P0 + P0.T)
    return cholesky(P0 / np.linalg.norm(P0, 2))


def shared_equilibria(systems) -> np.ndarray:
    """Orthonormal basis (n × k) of the directions n with Aᵢ·n = 0 for every one of ``systems`` (the
    matrices Aᵢ, n × n; k may be 0), to the relative tolerance SHARED_EQUILIBRIUM_TOL."""
    stacked = np.vstack(systems)
    return null_space(stacked, rcond=SHARED_EQUILIBRIUM_TOL)


def quotient(systems, equilibria: np.ndarray) -> list[np.ndarray]:
    """The systems on the orthogonal complement C of the shared equilibria N: as A·N = 0,
    d(Cᵀx)/dt = CᵀAC·(Cᵀx), so Cᵀx → 0 (convergence to the equilibria) is what CᵀAC certifies."""
    if equilibria.shape[1] == 0:
        return list(systems)
    complement = null_space(equilibria.T)  # orthonormal, ⟂ to the equilibria
    return [complement.T @ A @ complement for A in systems]


def lyapunov_feasible(systems, alpha: float):
    """P ≻ 0 with AᵢᵀP + PAᵢ + 2αP ≼ 0 for all i, checked in NumPy; None if none was found.
    ``systems``: the closed-loop matrices Aᵢ (n × n); ``alpha``: the decay rate α [1/s].

    Solved in the coordinates of the mean system's Lyapunov matrix, shifted by α and, if that
    fails numerically, unshifted."""
    for shift in dict.fromkeys((alpha, 0.0)):
        P = _lyapunov_in(conditioning(systems, shift), systems, alpha)
        if P is not None:
            return P
    return None


def _common_lyapunov_problem(n: int, count: int) -> LMIProblem:
    """min trace P s.t. P ≽ I, trace P ≤ 10⁶, AᵢᵀP + PAᵢ + 2αP ≼ −margin·I for ``count`` systems
    of size n; parameters "A" (the list of Aᵢ), "alpha" (1/s) and "margin"."""
    P = cp.Variable((n, n), symmetric=True)  # P ≽ I fixes the scale (the LMIs are homogeneous)
    A = [cp.Parameter((n, n)) for _ in range(count)]
    alpha, margin = cp.Parameter(), cp.Parameter(nonneg=True)
    constraints = [P >> np.eye(n)]
    constraints += [Ai.T @ P + P @ Ai + 2 * alpha * P << -margin * np.eye(n) for Ai in A]
    constraints.append(cp.trace(P) <= 1e6)
    problem = cp.Problem(cp.Minimize(cp.trace(P)), constraints)
    return LMIProblem(problem, {"A": A, "alpha": alpha, "margin": margin}, {"P": P})


def _lyapunov_in(R, systems, alpha: float):
    """The LMIs in y = R·x: min trace Py s.t. Py ≽ I, trace Py ≤ 10⁶,
    AᵢᵀPy + PyAᵢ + 2αPy ≼ −margin·I (Aᵢ the systems in y); P in x, or None if it fails the NumPy
    check. ``R``: n × n conditioning; ``systems``: the Aᵢ in x; ``alpha``: decay rate (1/s)."""
    Rinv = np.linalg.inv(R)
    scaled = R @ np.asarray(systems) @ Rinv
    count, n = scaled.shape[0], scaled.shape[-1]
    margin = LMI_MARGIN * max(1.0, np.linalg.norm(scaled, 2, axis=(1, 2)).max())
    problem = cached(("common_lyapunov", n, count), lambda: _common_lyapunov_problem(n, count))
    solution = problem.solve({"A": scaled, "alpha": alpha, "margin": margin})
    if not solution.found:
        return None
    Pv = solution.values["P"]
    P = R.T @ (0.5 * (Pv + Pv.T)) @ R
    P = 0.5 * (P + P.T)
    return P if lyapunov_holds(P, systems, alpha) else None


def lyapunov_holds(P, systems, alpha: float, tol: float = 0.0) -> bool:
    """NumPy check, independent of the solver: P ≻ 0 and every AᵢᵀP + PAᵢ + 2αP ≼ ``tol``·I (its
    largest eigenvalue at most ``tol``), Aᵢ the ``systems`` (n × n) and α = ``alpha`` [1/s]."""
    if np.linalg.eigvalsh(P).min() <= 0:
        return False
    return all(np.linalg.eigvalsh(A.T @ P + P @ A + 2 * alpha * P).max() <= tol for A in systems)


def in_hull(vertices, point) -> bool:
    """Is ``point`` (a matrix) a convex combination of ``vertices``? (linear program)"""
    V = np.array([v.ravel() for v in vertices]).T
    n = V.shape[1]
    res = linprog(np.zeros(n), A_eq=np.vstack([V, np.ones((1, n))]), b_eq=np.append(point.ravel(), 1.0),
                  bounds=[(0, None)] * n, method="highs")
    return res.status == 0


@dataclass(frozen=True)
class Certificate:
    """A common quadratic Lyapunov function over a parameter box (or why there is none)."""

    certified: bool
    """A common P was found and passed the NumPy check."""
    alpha: float
    """Certified decay rate α [1/s]; NaN if none."""
    P: np.ndarray | None = field(repr=False)
    """The Lyapunov matrix, on the quotient coordinates if shared equilibria exist; None if none."""
    box: dict
    """Name → (low, high), in the parameters' units."""
    n_vertices: int
    """Number of the box's corners [-]."""
    n_grid: int
    """Number of grid systems [-]: points^d, d the number of parameters."""
    grid_in_vertex_hull: float
    """Fraction of grid systems inside the vertices' convex hull [-]; NaN if not computed."""
    worst_grid_eigenvalue: float
    """Largest real part of an eigenvalue over the grid [1/s], shared equilibria excluded."""
    destabilising_point: dict | None
    """A grid point (name → value) with an unstable closed loop, the least stable one; None if none."""
    shared_equilibria: int = 0
    """Dimension of the equilibrium set factored out [-] (0: the origin)."""
    systems: list = field(repr=False, default_factory=list)
    """The certified (quotient) systems, the vertices first, then the grid."""
    points: list = field(repr=False, default_factory=list)
    """Each system's parameter values (name → value), in the order of ``systems``."""
    alpha_censored: str = field(default="", kw_only=True)
    """Censoring of ``alpha``: "upper" when α reached alpha_max, the search's top (a bound, not a result)."""

    def system_table(self) -> pd.DataFrame:
        """Per system: its parameters, vertex or grid, slowest mode and the certificate's slack."""
        rows = []
        for k, (values, A) in enumerate(zip(self.points, self.systems)):
            slack = np.nan
            if self.certified:
                slack = float(np.linalg.eigvalsh(A.T @ self.P + self.P @ A + 2 * self.alpha * self.P).max())
            rows.append({**values, "kind": "vertex" if k < self.n_vertices else "grid",
                         "max_real_eigenvalue": float(np.linalg.eigvals(A).real.max()),
                         "lyapunov_max_eigenvalue": slack})
        return pd.DataFrame(rows)

    def verify(self, tol: float = 0.0) -> bool:
        """Independent check in NumPy: certified, P ≻ 0 and every AᵢᵀP + PAᵢ + 2αP ≼ 0, up to ``tol``
        on its largest eigenvalue."""
        return self.certified and lyapunov_holds(self.P, self.systems, self.alpha, tol)

    def to_dict(self) -> dict:
        """The verdict, α [1/s], the box, the vertex and grid counts, the grid's hull share and slowest
        mode [1/s], the destabilising point, shared equilibria, censoring and P's eigenvalues, JSON-safe."""
        return {"certified": self.certified, "alpha": self.alpha, "box": self.box,
                "n_vertices": self.n_vertices, "n_grid": self.n_grid,
                "grid_in_vertex_hull": self.grid_in_vertex_hull,
                "worst_grid_eigenvalue": self.worst_grid_eigenvalue,
                "destabilising_point": self.destabilising_point,
                "shared_equilibria": self.shared_equilibria, "alpha_censored": self.alpha_censored,
                "P_eigenvalues": None if self.P is None else np.linalg.eigvalsh(self.P).tolist()}


def box_points(box: dict, points: int):
    """(corners, grid) of a ``box`` {name: (low, high)} as tuples of values in the box's order: its
    2^d corners and the grid of ``points`` evenly spaced values per parameter (ends included)."""
    names = list(box)
    corners = list(itertools.product(*[box[n] for n in names]))
    grid = list(itertools.product(*[np.linspace(*box[n], points) for n in names]))
    return corners, grid


def distinct(systems) -> list[np.ndarray]:
    """The systems without repeats (a box's vertices are also grid points): each LMI imposed once."""
    seen, out = set(), []
    for A in systems:
        key = A.tobytes()
        if key not in seen:
            seen.add(key)
            out.append(A)
    return out


def certify_systems(system: Callable[[dict], np.ndarray], box: dict[str, tuple[float, float]],
                    points: int = 5, alpha_max: float = 5.0, iterations: int = 10,
                    hull: bool = True) -> Certificate:
    """Common-Lyapunov certificate over ``box`` ({name: (low, high)}, the parameters' units);
    ``system(values)`` is the closed-loop A there. ``points``: grid values per parameter (the corners
    are among them); ``alpha_max``: top of the decay-rate search [1/s] (α reaching it is censored);
    ``iterations``: decay-rate bisections (0: is there any P, α = 0); ``hull``: compute the share of
    grid systems inside the vertices' hull (one linear program each; NaN without). Returns a
    Certificate."""
    names = list(box)
    corners, grid = box_points(box, points)
    memo = {}

    def at(values) -> np.ndarray:  # every vertex is a grid point: evaluated once
        key = tuple(map(float, values))
        if key not in memo:
            memo[key] = system(dict(zip(names, key)))
        return memo[key]
    vertices, dense = [at(v) for v in corners], [at(g) for g in grid]
    equilibria = shared_equilibria(vertices + dense)
    q_vertices, q_dense = quotient(vertices, equilibria), quotient(dense, equilibria)
    eig = [np.linalg.eigvals(A).real.max() for A in q_dense]
    worst = int(np.argmax(eig))
    bad = dict(zip(names, map(float, grid[worst]))) if eig[worst] >= 0 else None
    inside = float(np.mean([in_hull(vertices, A) for A in dense])) if hull else float("nan")
    systems = q_vertices + q_dense
    lmis = distinct(systems)
    best, censored = None, ""
    P0 = lyapunov_feasible(lmis, 0.0) if bad is None else None
    if P0 is not None:
        top = min(alpha_max, -eig[worst])  # α cannot exceed the slowest mode: only alpha_max censors
        lo, hi, best = 0.0, top, (0.0, P0)
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            P = lyapunov_feasible(lmis, mid)
            if P is None:
                hi = mid
            else:
                lo, best = mid, (mid, P)
        censored = "upper" if iterations and hi == top and top == alpha_max < -eig[worst] else ""
    certified = best is not None
    return Certificate(certified, best[0] if certified else float("nan"), best[1] if certified else None,
                       {n: tuple(map(float, box[n])) for n in names}, len(vertices), len(dense), inside,
                       float(eig[worst]), bad, equilibria.shape[1], systems,
                       [dict(zip(names, map(float, v))) for v in corners + grid], alpha_censored=censored)


def largest_certified_box(certify: Callable[[dict], Certificate], nominal: dict[str, float],
                          half_widths: dict[str, float], scale_max: float = 4.0, tol: float = 0.05):
    """Bisection on s for the largest box nominal ± s·half_width that ``certify(box)`` certifies.

    ``nominal``: {name: value} and ``half_widths``: {name: half-width}, in the parameters' units (the
    box spans the names of ``half_widths``); ``scale_max``: the largest s tried [-]; ``tol``: the
    bisection's tolerance on s [-]. A box that leaves the parameters' valid range (ValueError) counts
    as not certified. Returns (s, certificate of that box); s = 0 and None if even the smallest box
    fails.
    """
    def box(s):
        return {n: (nominal[n] - s * w, nominal[n] + s * w) for n, w in half_widths.items()}

    lo, hi, best = 0.0, scale_max, None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        try:
            cert = certify(box(mid))
        except ValueError:  # the box left the parameters' valid range (e.g. a negative mass)
            cert = None
        if cert is not None and cert.certified:
            lo, best = mid, cert
        else:
            hi = mid
    return lo, best


def certified_interval_end(certify: Callable[[dict], object], name: str, start: float, end: float,
                           tol: float) -> float:
    """Largest b in (start, end] with [start, b] certified for parameter ``name`` (NaN if none), by
    bisection to ``tol`` (``start``, ``end`` and ``tol`` in the parameter's unit; ``end`` itself if
    all of [start, end] is); ``certify(box)`` returns any certificate with a ``certified`` flag."""
    lo, hi, found = start, end, False
    if certify({name: (start, end)}).certified:
        return float(end)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if certify({name: (start, mid)}).certified:
            lo, found = mid, True
        else:
            hi = mid
    return float(lo) if found else float("nan")
