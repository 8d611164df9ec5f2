"""Stability certificates for a parameter box (issue "Robustness you can certify", part 1).

For the self-balancing chair and any controller, the closed loop is linearised at the upright
equilibrium (plant by CasADi Jacobians, controller law by finite differences, so PI, LQR and the
sliding mode's boundary layer alike) at the box's vertices and on a dense grid. A common quadratic
Lyapunov function P ≻ 0 with AᵢᵀP + PAᵢ + 2αP ≼ 0 for every system is sought with cvxpy, α as large
as bisection finds. Because the closed loop depends nonlinearly on the parameters, the vertices'
convex hull need not contain the grid's systems (checked by a linear program, reported); the
certificate is therefore taken over the polytope spanned by all grid and vertex systems — a
polytopic over-bound of the parameter dependence at the grid's resolution.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog

from wheeliekit.control.balance_fit import linear_model
from wheeliekit.params.balance import BalanceParams

LMI_MARGIN = 1e-6  # P ≽ margin·I, and the strictness the NumPy check allows


def controller_gains(controller) -> tuple[np.ndarray, np.ndarray]:
    """(∂u/∂x over the full x = (v, ω, θ̇3, θ3), ∂u/∂ξ) at the origin, by central differences."""
    nz = controller.n_integrators
    r = np.zeros(len(controller.mode.outputs))
    h = 1e-7

    def u(x, z):
        return controller.output(x, r, z)[1]

    Gx = np.column_stack([(u(h * e, np.zeros(nz)) - u(-h * e, np.zeros(nz))) / (2 * h) for e in np.eye(4)])
    Gz = np.column_stack([(u(np.zeros(4), h * e) - u(np.zeros(4), -h * e)) / (2 * h) for e in np.eye(nz)])
    return Gx, Gz


def integrator_output_matrix(controller) -> np.ndarray:
    """ξ̇ = −M·x (+ r): rows pick the integrated outputs (for the sliding mode: its own, then ω)."""
    outputs = list(getattr(controller, "integrated", ())) + [1] if hasattr(controller, "integrated") \
        else list(controller.mode.outputs)
    return np.array([[1.0 if j == i else 0.0 for j in range(4)] for i in outputs])


def closed_loop(controller, params: BalanceParams) -> np.ndarray:
    A, B = linear_model(params)
    Gx, Gz = controller_gains(controller)
    Cz = integrator_output_matrix(controller)
    nz = Gz.shape[1]
    return np.block([[A + B @ Gx, B @ Gz], [-Cz, np.zeros((nz, nz))]])


@dataclass(frozen=True)
class Certificate:
    certified: bool
    alpha: float  # certified decay rate (1/s); NaN if none
    P: np.ndarray | None = field(repr=False)
    box: dict  # name → (low, high)
    n_vertices: int
    n_grid: int
    grid_in_vertex_hull: float  # fraction of grid systems inside the vertices' convex hull
    worst_grid_eigenvalue: float  # largest real part over the grid (sampled check)
    destabilising_point: dict | None  # a grid point with an unstable closed loop, if any
    systems: list = field(repr=False, default_factory=list)

    def verify(self, tol: float = 0.0) -> bool:
        """Independent check in NumPy: P ≻ 0 and every AᵢᵀP + PAᵢ + 2αP ≼ 0."""
        if not self.certified:
            return False
        if np.linalg.eigvalsh(self.P).min() <= 0:
            return False
        return all(np.linalg.eigvalsh(A.T @ self.P + self.P @ A + 2 * self.alpha * self.P).max() <= tol
                   for A in self.systems)

    def to_dict(self) -> dict:
        return {"certified": self.certified, "alpha": self.alpha, "box": self.box,
                "n_vertices": self.n_vertices, "n_grid": self.n_grid,
                "grid_in_vertex_hull": self.grid_in_vertex_hull,
                "worst_grid_eigenvalue": self.worst_grid_eigenvalue,
                "destabilising_point": self.destabilising_point,
                "P_eigenvalues": None if self.P is None else np.linalg.eigvalsh(self.P).tolist()}


def _conditioning(systems) -> np.ndarray:
    """R with Rᵀ R = P0, P0 the Lyapunov matrix of the mean system: in y = R·x the LMIs are near I."""
    from scipy.linalg import cholesky, solve_continuous_lyapunov
    A0 = np.mean(systems, axis=0)
    if np.linalg.eigvals(A0).real.max() >= 0:
        return np.eye(A0.shape[0])
    P0 = solve_continuous_lyapunov(A0.T, -np.eye(A0.shape[0]))
    P0 = 0.5 * (P0 + P0.T)
    return cholesky(P0 / np.linalg.norm(P0, 2))


def _feasible(systems, alpha: float):
    R = _conditioning(systems)
    Rinv = np.linalg.inv(R)
    Py = _feasible_scaled([R @ A @ Rinv for A in systems], alpha)
    if Py is None:
        return None
    P = R.T @ Py @ R
    P = 0.5 * (P + P.T)
    ok = np.linalg.eigvalsh(P).min() > 0 and all(
        np.linalg.eigvalsh(A.T @ P + P @ A + 2 * alpha * P).max() <= 0.0 for A in systems)
    return P if ok else None


def _feasible_scaled(systems, alpha: float):
    import cvxpy as cp
    n = systems[0].shape[0]
    P = cp.Variable((n, n), symmetric=True)
    cons = [P >> np.eye(n), cp.trace(P) <= 1e6]  # P ≽ I fixes the scale (the LMIs are homogeneous)
    cons += [A.T @ P + P @ A + 2 * alpha * P << -LMI_MARGIN * np.eye(n) for A in systems]
    prob = cp.Problem(cp.Minimize(cp.trace(P)), cons)
    for solver in (cp.CLARABEL, cp.SCS):
        try:
            prob.solve(solver=solver)
            break
        except BaseException:  # noqa: B036 — Clarabel panics (a Rust PanicException) on bad conditioning
            continue
    else:
        return None
    if prob.status not in ("optimal", "optimal_inaccurate") or P.value is None:
        return None
    return 0.5 * (P.value + P.value.T)


def _in_hull(vertices, point) -> bool:
    V = np.array([v.ravel() for v in vertices]).T
    n = V.shape[1]
    res = linprog(np.zeros(n), A_eq=np.vstack([V, np.ones((1, n))]), b_eq=np.append(point.ravel(), 1.0),
                  bounds=[(0, None)] * n, method="highs")
    return res.status == 0


def certify_box(controller, base: BalanceParams, box: dict[str, tuple[float, float]], points: int = 5,
                alpha_max: float = 5.0, iterations: int = 14) -> Certificate:
    """Common-Lyapunov certificate over ``box`` (e.g. {"m4": (60, 120), "l4": (0.3, 0.45)})."""
    names = list(box)
    corners = list(itertools.product(*[box[n] for n in names]))
    grid = list(itertools.product(*[np.linspace(*box[n], points) for n in names]))

    def system(values):
        return closed_loop(controller, base.model_copy(update=dict(zip(names, map(float, values)))))

    vertices = [system(v) for v in corners]
    dense = [system(g) for g in grid]
    eig = [np.linalg.eigvals(A).real.max() for A in dense]
    worst = int(np.argmax(eig))
    bad = dict(zip(names, map(float, grid[worst]))) if eig[worst] >= 0 else None
    inside = float(np.mean([_in_hull(vertices, A) for A in dense]))
    systems = vertices + dense
    lo, hi, best = 0.0, alpha_max, None
    P0 = _feasible(systems, 0.0) if bad is None else None
    if P0 is not None:
        best = (0.0, P0)
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            P = _feasible(systems, mid)
            if P is None:
                hi = mid
            else:
                lo, best = mid, (mid, P)
    certified = best is not None
    return Certificate(certified, best[0] if certified else float("nan"), best[1] if certified else None,
                       {n: tuple(map(float, box[n])) for n in names}, len(vertices), len(dense), inside,
                       float(eig[worst]), bad, systems)


def largest_certified_box(controller, base: BalanceParams, half_widths: dict[str, float],
                          scale_max: float = 4.0, tol: float = 0.05, points: int = 4):
    """Bisection on s for the largest box nominal ± s·half_width that certify_box certifies."""
    nominal = {n: float(getattr(base, n)) for n in half_widths}

    def box(s):
        return {n: (nominal[n] - s * w, nominal[n] + s * w) for n, w in half_widths.items()}

    lo, hi, best = 0.0, scale_max, None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        try:
            cert = certify_box(controller, base, box(mid), points, iterations=6)
        except ValueError:
            cert = None
        if cert is not None and cert.certified:
            lo, best = mid, cert
        else:
            hi = mid
    return lo, best


def certified_mass_limit(controller, base: BalanceParams, m_max: float = 400.0, tol: float = 2.0) -> dict:
    """Largest m such that the closed loop is certified (common P) for every m4 in [nominal, m]."""
    m0 = float(base.m4)
    lo, hi, best = m0, m_max, None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        cert = certify_box(controller, base, {"m4": (m0, mid)}, points=6, iterations=1)
        if cert.certified:
            lo, best = mid, cert
        else:
            hi = mid
    return {"m4_certified": lo if best is not None else float("nan"), "from": m0}
