"""Certificates for sampled laws: a common quadratic Lyapunov function of the sampled-data loop.

A law with a period Ts acts on the chair through a zero-order hold, so its closed loop, linearised
at upright (eq 4.63's form, rolling resistance off as in §4.8), is the discrete system

    x̂[k+1] = Aᵢ·x̂[k],  Aᵢ = [[Φ + Γ·Gx, Γ·Gz], [−Ts·C, I]],  (Φ, Γ) = ZOH of (A, B) over Ts,

with (Gx, Gz) the law's gains at the origin (central differences: PI, LQR, robust, scheduled, the
discrete sliding mode inside its band, the sampled sliding mode's boundary layer) and the
integrators ξ[k+1] = ξ[k] + Ts·(r − C·x[k]) as the simulators run them. Clarabel (through cvxpy,
one DPP problem per number of systems and size, ``control.lmi``) seeks P ≻ 0 with
AᵢᵀPAᵢ − ρ²P ≼ 0 for every vertex and grid system of a box; the decay radius ρ < 1 is bisected
(α = −ln ρ / Ts is the equivalent continuous rate). Shared equilibria (Freerun's free rolling:
Aᵢn = n) are factored out as in ``robustness.lyapunov``; every answer is re-checked in NumPy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import pandas as pd
from scipy.linalg import cholesky, solve_discrete_lyapunov

from wheeliekit.control.balance_fit import linear_model
from wheeliekit.control.design import zoh
from wheeliekit.control.lmi import LMIProblem, cached
from wheeliekit.params.balance import BalanceParams
from wheeliekit.robustness.certificates import controller_gains, integrator_output_matrix, law_for
from wheeliekit.robustness.lyapunov import (Certificate, box_points, certified_interval_end, in_hull,
                                            quotient, shared_equilibria)

DISCRETE_MARGIN = 1e-7  # strictness asked of the solver, relative to the largest ‖Aᵢ‖₂²
SAMPLED_LOCAL = "common P, AᵀPA − P ≺ 0, over [nominal, value] (sampled loop, linearised, unsaturated)"


def sampled_closed_loop(controller, params: BalanceParams) -> np.ndarray:
    """The sampled closed loop in (v, ω, θ̇3, θ3, ξ) at upright rest, unsaturated (one period): the
    ZOH of ``params``' chair linearised at upright, closed by the sampled law ``controller`` (its
    period Ts [s]; a mass-scheduled law's gains at the chair's m4). Returns Aᵢ, (4 + nξ) × (4 + nξ)."""
    law = law_for(controller, params)
    Ts = law.Ts
    Phi, Gam = zoh(*linear_model(params), Ts)
    Gx, Gz = controller_gains(law)
    Cz = integrator_output_matrix(law)
    nz = Gz.shape[1]
    return np.block([[Phi + Gam @ Gx, Gam @ Gz], [-Ts * Cz, np.eye(nz)]])


def discrete_lyapunov_holds(P, systems, radius: float, tol: float = 0.0) -> bool:
    """NumPy check, independent of the solver: P ≻ 0 and every AᵢᵀPAᵢ − ρ²P ≼ ``tol``·I (its largest
    eigenvalue at most ``tol``), Aᵢ the ``systems`` (n × n) and ρ = ``radius``, the decay per period [-]."""
    if np.linalg.eigvalsh(P).min() <= 0:
        return False
    return all(np.linalg.eigvalsh(A.T @ P @ A - radius ** 2 * P).max() <= tol for A in systems)


def _conditioning(systems) -> np.ndarray:
    """R with RᵀR = P0, the discrete Lyapunov matrix of the mean system (identity if unstable)."""
    A0 = np.mean(systems, axis=0)
    if np.abs(np.linalg.eigvals(A0)).max() >= 1.0:
        return np.eye(A0.shape[0])
    P0 = solve_discrete_lyapunov(A0.T, np.eye(A0.shape[0]))
    P0 = 0.5 * (P0 + P0.T)
    return cholesky(P0 / np.linalg.norm(P0, 2))


def _discrete_lyapunov_problem(n: int, count: int) -> LMIProblem:
    """min trace P s.t. P ≽ I, trace P ≤ 10⁶, AᵢᵀPAᵢ − ρ²P ≼ −margin·I for ``count`` systems of
    size n; parameters "AA" (per system Aᵢᵀ ⊗ Aᵢᵀ, n² × n²), "radius2" (ρ²) and "margin".

    AᵢᵀPAᵢ is a product of the parameter with itself around P, which DPP does not allow; it is
    written as the linear map it is, vec(AᵢᵀPAᵢ) = (Aᵢᵀ ⊗ Aᵢᵀ)·vec(P) (column-major vec)."""
    P = cp.Variable((n, n), symmetric=True)  # P ≽ I fixes the scale (the LMIs are homogeneous)
    AA = [cp.Parameter((n * n, n * n)) for _ in range(count)]
    radius2, margin = cp.Parameter(nonneg=True), cp.Parameter(nonneg=True)

    def congruence(K):  # AᵀPA, K = Aᵀ ⊗ Aᵀ
        return cp.reshape(K @ cp.vec(P, order="F"), (n, n), order="F")
    constraints = [P >> np.eye(n)]
    constraints += [congruence(K) - radius2 * P << -margin * np.eye(n) for K in AA]
    constraints.append(cp.trace(P) <= 1e6)
    problem = cp.Problem(cp.Minimize(cp.trace(P)), constraints)
    return LMIProblem(problem, {"AA": AA, "radius2": radius2, "margin": margin}, {"P": P})


def discrete_lyapunov_feasible(systems, radius: float):
    """P ≻ 0 with AᵢᵀPAᵢ − ρ²P ≼ 0 for all i (checked in NumPy), or None.

    ``systems``: the sampled closed loops Aᵢ (n × n); ``radius``: the decay per period ρ. Solved in
    the coordinates of the mean system's discrete Lyapunov matrix and, if that fails, unscaled."""
    for R in (_conditioning(systems), np.eye(systems[0].shape[0])):
        Rinv = np.linalg.inv(R)
        scaled = R @ np.asarray(systems) @ Rinv
        count, n = scaled.shape[0], scaled.shape[-1]
        margin = DISCRETE_MARGIN * max(1.0, np.linalg.norm(scaled, 2, axis=(1, 2)).max() ** 2)
        problem = cached(("discrete_lyapunov", n, count),
                         lambda n=n, count=count: _discrete_lyapunov_problem(n, count))
        solution = problem.solve({"AA": [np.kron(A.T, A.T) for A in scaled], "radius2": radius ** 2,
                                  "margin": margin})
        if not solution.found:
            continue
        Pv = solution.values["P"]
        P = R.T @ (0.5 * (Pv + Pv.T)) @ R
        P = 0.5 * (P + P.T)
        if discrete_lyapunov_holds(P, systems, radius):
            return P
    return None


@dataclass(frozen=True)
class DiscreteCertificate(Certificate):
    """A common quadratic Lyapunov function of a sampled loop over a box: ‖x̂[k]‖_P ≤ ρᵏ‖x̂[0]‖_P.
    ``alpha`` = −ln ρ / Ts [1/s]; ``worst_grid_eigenvalue`` = ln max|λ| / Ts [1/s] over the grid."""

    Ts: float = 0.0
    """The law's sampling period [s]."""
    radius: float = float("nan")
    """Certified decay per period ρ [-]; NaN if none."""
    worst_grid_radius: float = float("nan")
    """Largest |λ| over the grid (its spectral radius) [-], shared equilibria excluded."""

    def system_table(self) -> pd.DataFrame:
        """Per system: its parameters, vertex or grid, slowest mode as a rate ln max|λ| / Ts [1/s],
        spectral radius and the certificate's slack."""
        rows = []
        for k, (values, A) in enumerate(zip(self.points, self.systems)):
            slack = np.nan
            if self.certified:
                slack = float(np.linalg.eigvalsh(A.T @ self.P @ A - self.radius ** 2 * self.P).max())
            rows.append({**values, "kind": "vertex" if k < self.n_vertices else "grid",
                         "max_real_eigenvalue": float(np.log(np.abs(np.linalg.eigvals(A)).max()) / self.Ts),
                         "spectral_radius": float(np.abs(np.linalg.eigvals(A)).max()),
                         "lyapunov_max_eigenvalue": slack})
        return pd.DataFrame(rows)

    def verify(self, tol: float = 0.0) -> bool:
        """Independent check in NumPy: certified, P ≻ 0 and every AᵢᵀPAᵢ − ρ²P ≼ 0, up to ``tol`` on
        its largest eigenvalue."""
        return self.certified and discrete_lyapunov_holds(self.P, self.systems, self.radius, tol)

    def to_dict(self) -> dict:
        """The certificate's dict with Ts [s], the certified decay per period ρ, the grid's largest
        |λ| and the criterion."""
        return {**super().to_dict(), "Ts": self.Ts, "radius": self.radius,
                "worst_grid_radius": self.worst_grid_radius,
                "criterion": "sampled loop: AᵢᵀPAᵢ − ρ²P ≼ 0 (alpha = −ln ρ / Ts)"}


def certify_systems_discrete(system, box: dict, Ts: float, points: int = 5, iterations: int = 10,
                             radius_min: float | None = None) -> DiscreteCertificate:
    """Common discrete Lyapunov certificate over ``box`` ({name: (low, high)}, the parameters' units);
    ``system(values)`` is the sampled loop there, of period ``Ts`` [s]. ``points``: grid values per
    parameter (the corners are among them); ``iterations``: bisections of the radius (0: is there any P
    with ρ just below 1), between the grid's spectral radius (or ``radius_min`` [-], if larger) and 1.
    Returns a DiscreteCertificate."""
    names = list(box)
    corners, grid = box_points(box, points)
    vertices = [system(dict(zip(names, map(float, v)))) for v in corners]
    dense = [system(dict(zip(names, map(float, g)))) for g in grid]
    n = vertices[0].shape[0]
    equilibria = shared_equilibria([A - np.eye(n) for A in vertices + dense])
    q_vertices, q_dense = quotient(vertices, equilibria), quotient(dense, equilibria)
    spectral = [np.abs(np.linalg.eigvals(A)).max() for A in q_dense]
    worst = int(np.argmax(spectral))
    bad = dict(zip(names, map(float, grid[worst]))) if spectral[worst] >= 1.0 else None
    inside = float(np.mean([in_hull(vertices, A) for A in dense]))
    systems = q_vertices + q_dense
    best = None
    top = 1.0 - 1e-9
    P1 = discrete_lyapunov_feasible(systems, top) if bad is None else None
    if P1 is not None:
        lo = max(spectral[worst], radius_min or 0.0)
        hi, best = top, (top, P1)
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            P = discrete_lyapunov_feasible(systems, mid)
            if P is None:
                lo = mid
            else:
                hi, best = mid, (mid, P)
    certified = best is not None
    radius = best[0] if certified else float("nan")
    return DiscreteCertificate(
        certified, -math.log(radius) / Ts if certified else float("nan"), best[1] if certified else None,
        {k: tuple(map(float, box[k])) for k in names}, len(vertices), len(dense), inside,
        float(math.log(max(spectral[worst], 1e-300)) / Ts), bad, equilibria.shape[1], systems,
        [dict(zip(names, map(float, v))) for v in corners + grid], Ts, radius, float(spectral[worst]))


def certify_box_discrete(controller, base: BalanceParams, box: dict[str, tuple[float, float]],
                         points: int = 5, iterations: int = 10) -> DiscreteCertificate:
    """Common discrete Lyapunov certificate of the sampled law ``controller`` (its period Ts) over
    ``box`` ({name: (low, high)} of BalanceParams fields, e.g. kg, m) about the chair ``base``;
    ``points``: grid values per parameter; ``iterations``: bisections of the radius. Returns a
    DiscreteCertificate."""
    def system(values):
        return sampled_closed_loop(controller, base.model_copy(update=values))
    return certify_systems_discrete(system, box, controller.Ts, points, iterations)


def certified_parameter_limit_discrete(controller, base: BalanceParams, name: str, end: float,
                                       tol: float, points: int = 6) -> float:
    """Largest b with one P certifying the sampled loop of ``controller`` for every value of ``name``
    in [nominal, b] (nominal: its value in ``base``; decay radius below 1), searched up to ``end`` by
    bisection to ``tol`` (both in the parameter's unit) on a grid of ``points`` values; NaN if not even
    a small interval."""
    start = float(getattr(base, name))
    return certified_interval_end(lambda box: certify_box_discrete(controller, base, box, points, 0),
                                  name, start, end, tol)


def sampled_cell(table: str, controller, params: BalanceParams, quantity: str, condition: str,
                 searched: str, bracket: tuple[float, float], tol: float) -> tuple[float, str]:
    """A limit table's cell for a sampled law: (certified value, how — or why not covered).

    ``table``: "6.1"–"6.3" or "6.4"; ``controller``: the sampled law; ``params``: the chair;
    ``quantity`` and ``condition``: the cell (balance_limits.limit_cases); ``searched``: the parameter
    (Table 6.4); ``bracket``: its simulated (low, high), searched up to high; ``tol``: the bisection's
    tolerance (the parameter's unit). Only Table 6.4's cells are certified (SAMPLED_LOCAL); the
    others are NaN, with why."""
    if table == "6.4":
        value = certified_parameter_limit_discrete(controller, params, searched, bracket[1], tol)
        how = SAMPLED_LOCAL
        if condition == "2":
            how += "; the 10° tilt itself is not covered: no invariant ellipsoid for sampled laws"
        return value, how if not math.isnan(value) else f"not certified: {how}"
    if quantity == "chassis_longitudinal_lean":
        return math.nan, "not covered: no region of attraction for sampled laws"
    return math.nan, "not covered: a user's lean moves the equilibrium"
