"""Saturation-aware region of attraction: an invariant ellipsoid from LMIs (plant-independent).

For ẋ = A·x + B·sat(u) + E·(u − sat u), u = G·x (E: the integrators' back-calculation anti-windup;
zero without one), the ellipsoid ℰ = {x : xᵀQ⁻¹x ≤ 1} is contractively invariant — so it lies in
the region of attraction — if an auxiliary H exists with |hⱼ·x| ≤ u_max on ℰ and, for every
saturation pattern D (diagonal of 0/1: which inputs run linear), the vertex system

    M_D = A + B·(D·G + (I − D)·H) + E·(I − D)·(G − H)

satisfies M_D·Q + Q·M_Dᵀ ≺ 0 (Hu & Lin's convex-hull representation of sat(G·x)). With Z = H·Q the
conditions are LMIs in (Q, Z); the ellipsoid is stretched along a direction d (e.g. the initial
chassis tilt) by minimising γ subject to [[γ, dᵀ], [d, Q]] ≽ 0, so t·d ∈ ℰ for |t| ≤ 1/√γ.

Several systems (the vertices and grid of a parameter box, or the Jacobians of a nonlinear plant
over a box of states) are handled at once: one ellipsoid for all of them. Extra linear bounds
|c·x| ≤ b on ℰ (a fall angle, the state box of such Jacobians) are LMIs too.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from wheeliekit.control.lmi import LMIProblem, cached
from wheeliekit.robustness.lyapunov import conditioning

ELLIPSOID_MARGIN = 1e-3  # decay rate asked of the solver, relative to the largest ‖A‖₂ (conditioned)
BOUND_MARGIN = 1e-4  # bounds asked of the solver are this much (relative) tighter than those checked


@dataclass(frozen=True)
class LoopVertex:
    """One linear closed loop before saturation: ẋ = A x + B sat(G x) + E (G x − sat(G x))."""

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    E: np.ndarray | None = None

    def vertex_matrices(self, H: np.ndarray):
        """M_D for every saturation pattern D (Hu & Lin), with auxiliary feedback H."""
        m = self.B.shape[1]
        E = np.zeros_like(self.B) if self.E is None else self.E
        out = []
        for pattern in itertools.product((0.0, 1.0), repeat=m):
            D = np.diag(pattern)
            Dm = np.eye(m) - D
            out.append(self.A + self.B @ (D @ self.G + Dm @ H) + E @ Dm @ (self.G - H))
        return out


@dataclass(frozen=True)
class RegionCertificate:
    """An invariant ellipsoid {xᵀPx ≤ 1} under the input bound, and how far it reaches along d."""

    certified: bool
    """An ellipsoid was found and passed the NumPy check (``verify``)."""
    reach: float
    """Largest t with t·d inside the ellipsoid (units of d, e.g. rad); NaN if none."""
    P: np.ndarray | None = field(repr=False)
    """The ellipsoid {xᵀPx ≤ 1} (n × n); None if none."""
    H: np.ndarray | None = field(repr=False)
    """The auxiliary feedback (m × n: per input a row hⱼ, |hⱼ·x| ≤ u_max on the ellipsoid); None if none."""
    u_max: np.ndarray = field(repr=False, default=None)
    """The input bound, per input, in the loops' input units (V or N·m)."""
    direction: np.ndarray = field(repr=False, default=None)
    """The direction d (n) along which ``reach`` is measured."""
    loops: list = field(repr=False, default_factory=list)
    """The LoopVertex systems the ellipsoid holds for (every one is checked)."""
    bounds: list = field(repr=False, default_factory=list)
    """Extra bounds |c·x| ≤ b on the ellipsoid, as pairs (c, b) (c of size n, b in the units of c·x)."""
    status: str = ""
    """The solver's status, or why there is no certificate."""
    censored: str = field(default="", kw_only=True)
    """Censoring of ``reach``: "upper" when a bound that was a choice stopped it (a bound, not a result)."""

    def verify(self, tol: float = 0.0) -> bool:
        """Independent NumPy check: P ≻ 0; every M_Dᵀ P + P M_D ≼ 0; |hⱼ x| ≤ u_max and every extra
        bound on the ellipsoid; the point reach·d inside it. ``tol``: the relative slack allowed on the
        bounds (b²·(1 + tol)) and on the point (xᵀPx ≤ 1 + tol), none on the Lyapunov inequality."""
        if not self.certified:
            return False
        P, Q = self.P, np.linalg.inv(self.P)
        if np.linalg.eigvalsh(P).min() <= 0:
            return False
        for loop in self.loops:
            if any(np.linalg.eigvalsh(M.T @ P + P @ M).max() > 0 for M in loop.vertex_matrices(self.H)):
                return False
        rows = [(h, u) for h, u in zip(self.H, self.u_max)] + list(self.bounds)
        if any(c @ Q @ c > b ** 2 * (1 + tol) for c, b in rows):
            return False
        x0 = self.reach * self.direction
        return bool(x0 @ P @ x0 <= 1 + tol)

    @classmethod
    def refused(cls, status: str, u_max=None, direction=None, loops=(), bounds=()) -> "RegionCertificate":
        """No certificate, and why (``status``); ``u_max``, ``direction``, ``loops`` and ``bounds`` are
        kept as the fields of that name."""
        return cls(False, float("nan"), None, None, u_max, direction, list(loops), list(bounds), status)

    def to_dict(self) -> dict:
        """Whether certified, the reach (units of d), status, censoring, the number of loops and P's
        eigenvalues, JSON-safe."""
        return {"certified": self.certified, "reach": self.reach, "status": self.status,
                "reach_censored": self.censored, "n_loops": len(self.loops),
                "P_eigenvalues": None if self.P is None else np.linalg.eigvalsh(self.P).tolist()}


def invariant_ellipsoid(loops: list[LoopVertex], u_max, direction, bounds=(), bisections: int = 6,
                        at_least: float | None = None) -> RegionCertificate:
    """The invariant ellipsoid reaching furthest along ``direction`` for all ``loops`` at once.

    The reach is maximised directly (minimise γ); when the solver's answer fails the NumPy check —
    near the optimum the problem is ill-conditioned — the reach is bisected instead, each step a
    feasibility problem (smallest trace of Q) whose answer is checked the same way. With
    ``at_least``, only that reach is asked for: one feasibility problem (a yes/no question).

    ``u_max``: the input bound, per input or one for all, in the loops' input units (V or N·m);
    ``direction``: d (n); ``bounds``: [(c, b)], |c·x| ≤ b kept on the ellipsoid; ``bisections``: steps
    of the fallback bisection (0: none), between 0 and the smallest b/|c·d| (at most 1); ``at_least``
    in the units of d. Returns a RegionCertificate (``reach`` in the units of d)."""
    d = np.asarray(direction, float)
    m = loops[0].B.shape[1]
    u_max = np.broadcast_to(np.asarray(u_max, float), (m,)).copy()
    R = conditioning([lp.A + lp.B @ lp.G for lp in loops])
    lmi_loops = _distinct(loops)  # identical loops (e.g. a symmetric plant's Jacobians at ±x) once

    def attempt(reach):
        solution, status = _solve_lmis(lmi_loops, R, u_max, d, bounds, reach)
        if solution is None:
            return RegionCertificate.refused(status, u_max, d, loops, bounds)
        P, H = solution
        found = (1 - BOUND_MARGIN) / np.sqrt(float(d @ P @ d))  # reported a hair inside the boundary
        cert = RegionCertificate(True, found, P, H, u_max, d, loops, list(bounds), status)
        if cert.verify():
            return cert
        return RegionCertificate.refused(f"{status}; failed the NumPy check", u_max, d, loops, bounds)

    if at_least is not None:
        return attempt(at_least)
    best = attempt(None)
    if best.certified or bisections == 0:
        return best
    lo, hi = 0.0, min([b / abs(float(np.asarray(c) @ d)) for c, b in bounds if float(np.asarray(c) @ d)] + [1.0])
    found = None
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        cert = attempt(mid)
        if cert.certified:
            lo, found = max(mid, cert.reach), cert
        else:
            hi = mid
    return found or best


def _distinct(loops: list[LoopVertex]) -> list[LoopVertex]:
    """The loops without exact repeats (their LMIs would be imposed twice); the certificate is still
    checked on every loop."""
    seen, out = set(), []
    for lp in loops:
        key = b"".join(np.ascontiguousarray(m).tobytes() for m in (lp.A, lp.B, lp.G, 0 if lp.E is None else lp.E))
        if key not in seen:
            seen.add(key)
            out.append(lp)
    return out


def _ellipsoid_problem(n: int, m: int, count: int, reach_given: bool, n_bounds: int) -> LMIProblem:
    """The invariant-ellipsoid LMIs in (Q, Z = H·Q) for ``count`` vertex systems M_D (every loop ×
    saturation pattern), with Q ≽ 10⁻⁹·I and

        M_D·Q + Q·M_Dᵀ ≼ −margin·Q, written M_D·Q = [MQ  MZ]·[Q; Z] (MQ = A + B·D·G + E·(I − D)·G,
        MZ = (B − E)·(I − D)),
        [[corner, dᵀ], [d, Q]] ≽ 0 (t·d inside ℰ for |t| ≤ 1/√corner),
        [[u_j², z_j], [z_jᵀ, Q]] ≽ 0 per input j (|h_j·x| ≤ u_j on ℰ), and the same for each bound.

    ``reach_given``: the corner is a parameter ("corner" = 1/reach²) and trace Q is minimised;
    otherwise the corner is a variable γ and γ is minimised. Parameters "M" (list of [MQ  MZ]), "d",
    "corner", "u2" (per input), "c" (1 × n), "b2" (per bound: |c·x| ≤ b), "margin"."""
    Q = cp.Variable((n, n), symmetric=True)
    Z = cp.Variable((m, n))
    M = [cp.Parameter((n, n + m)) for _ in range(count)]  # [MQ  MZ] per vertex system
    d = cp.Parameter((n, 1))
    margin = cp.Parameter(nonneg=True)
    u2 = [cp.Parameter((1, 1), nonneg=True) for _ in range(m)]
    c = [cp.Parameter((1, n)) for _ in range(n_bounds)]
    b2 = [cp.Parameter((1, 1), nonneg=True) for _ in range(n_bounds)]
    parameters = {"M": M, "d": d, "margin": margin, "u2": u2, "c": c, "b2": b2}
    variables = {"Q": Q, "Z": Z}
    if reach_given:
        corner = parameters["corner"] = cp.Parameter((1, 1), nonneg=True)
        objective = cp.trace(Q)
    else:
        corner = variables["gamma"] = cp.Variable((1, 1))
        objective = corner[0, 0]
    constraints = [Q >> 1e-9 * np.eye(n), cp.bmat([[corner, d.T], [d, Q]]) >> 0]
    QZ = cp.vstack([Q, Z])
    for MD in M:
        MDQ = MD @ QZ  # M_D·Q
        constraints.append(MDQ + MDQ.T << -margin * Q)
    for j in range(m):
        constraints.append(cp.bmat([[u2[j], Z[j:j + 1]], [Z[j:j + 1].T, Q]]) >> 0)
    for ck, bk in zip(c, b2):
        constraints.append(cp.bmat([[bk, ck @ Q], [(ck @ Q).T, Q]]) >> 0)
    return LMIProblem(cp.Problem(cp.Minimize(objective), constraints), parameters, variables)


def _solve_lmis(loops, R, u_max, d, bounds, reach):
    """Solve the LMIs in y = R·x, every loop and saturation pattern at once: ``loops`` (LoopVertex),
    ``R`` (n × n conditioning), ``u_max`` (per input, the loops' input units), ``d`` (direction, n),
    ``bounds`` ([(c, b)]: |c·x| ≤ b), ``reach`` (None: maximise it; else the reach asked for, units
    of d). Returns ((P, H) in x, status), or (None, status)."""
    n, m = loops[0].B.shape
    Ri = np.linalg.inv(R)
    A = np.array([R @ lp.A @ Ri for lp in loops])
    B = np.array([R @ lp.B for lp in loops])
    G = np.array([lp.G @ Ri for lp in loops])
    E = np.array([np.zeros((n, m)) if lp.E is None else R @ lp.E for lp in loops])
    margin = ELLIPSOID_MARGIN * max(1.0, np.linalg.norm(A + B @ G, 2, axis=(1, 2)).max())
    # M_D·Q = (A + B·D·G + E·(I − D)·G)·Q + (B − E)·(I − D)·Z, per loop × pattern D
    D = np.array([np.diag(p) for p in itertools.product((0.0, 1.0), repeat=m)])[None]
    Dm = np.eye(m) - D
    Bl, El, Gl = B[:, None], E[:, None], G[:, None]
    MQ = (A[:, None] + Bl @ (D @ Gl) + (El @ Dm) @ Gl).reshape(-1, n, n)
    MZ = (Bl @ Dm - El @ Dm).reshape(-1, n, m)
    M = np.concatenate([MQ, MZ], axis=2)  # M_D·Q = [MQ  MZ]·[Q; Z]
    key = ("invariant_ellipsoid", n, m, len(M), reach is not None, len(bounds))
    problem = cached(key, lambda: _ellipsoid_problem(n, m, len(M), reach is not None, len(bounds)))
    values = {"M": M, "d": R @ d, "margin": margin,
              "u2": [(u_max[j] * (1 - BOUND_MARGIN)) ** 2 for j in range(m)],
              "c": [np.asarray(c, float) @ Ri for c, _ in bounds],
              "b2": [(b * (1 - BOUND_MARGIN)) ** 2 for _, b in bounds]}
    if reach is not None:
        values["corner"] = 1.0 / reach ** 2
    solution = problem.solve(values)
    if not solution.found:
        return None, solution.status
    Qy = solution.values["Q"]
    Qy = 0.5 * (Qy + Qy.T)
    Qx = Ri @ Qy @ Ri.T
    if np.linalg.eigvalsh(Qx).min() <= 0:
        return None, f"{solution.status}; Q is not positive definite"
    P = np.linalg.inv(0.5 * (Qx + Qx.T))
    return (0.5 * (P + P.T), solution.values["Z"] @ np.linalg.inv(Qy) @ R), solution.status


def best_ellipsoid(candidates, u_max, direction, bisections: int = 4, at_least: float | None = None):
    """The furthest-reaching ellipsoid over the ``candidates`` (LDIs): each is (loops, bounds,
    check_loops), the Lyapunov inequality re-checked in NumPy on ``check_loops`` (a finer grid of the
    same inclusion). With ``at_least``, the first candidate that reaches it. ``u_max``, ``direction``,
    ``bisections`` and ``at_least`` as in ``invariant_ellipsoid``. Returns a RegionCertificate (a
    refusal if no candidate passed)."""
    best = None
    for loops, bounds, check_loops in candidates:
        cert = invariant_ellipsoid(loops, u_max, direction, bounds, bisections, at_least)
        if cert.certified and holds_on(cert, check_loops):
            if best is None or cert.reach > best.reach:
                best = cert
            if at_least is not None:
                break
    return best or RegionCertificate.refused("no ellipsoid over the state boxes tried passed the checks")


def holds_on(cert: RegionCertificate, loops) -> bool:
    """The NumPy re-check of the Lyapunov inequality of ``cert`` (its P and H) on other ``loops`` (a
    finer grid): every M_Dᵀ P + P M_D ≼ 0."""
    P = cert.P
    return all(np.linalg.eigvalsh(M.T @ P + P @ M).max() <= 0 for lp in loops for M in lp.vertex_matrices(cert.H))

