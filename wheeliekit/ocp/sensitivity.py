"""First-order sensitivity of a solved NLP to its parameters and bounds (parametric NLP sensitivity).

At a solution w* of min f(w, p) s.t. lbg ≤ g(w, p) ≤ ubg, lbx ≤ w ≤ ubx with multipliers λ_g, λ_x
(CasADi's sign convention: ∇f + ∂gᵀλ_g + λ_x = 0), the active set — equality rows, fixed variables
and the bounds whose multiplier is not negligible — is held, and the KKT conditions are differentiated
along a direction (Δp, Δbounds):

    [ H   Aᵀ ] [Δw]     [ ∂(∇_w L)/∂p · Δp        ]
    [ A   0  ] [Δν]  = −[ ∂g_A/∂p · Δp − Δb_A      ]

with H = ∇²_ww L (L = f + λ_gᵀg), A the Jacobian of the active rows (unit rows for the active bounds)
and Δb_A the change of the active bound. Then Δf = ∇_w f·Δw + ∇_p f·Δp. Every derivative is CasADi's
(the solver's own exact Hessian of the Lagrangian, and ∂/∂p of the NLP's expressions); the linear
system is solved sparse (SciPy). Valid while the active set does not change: a bound that becomes
active or inactive under the perturbation is a kink of the outcome, which first order cannot see.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

ACTIVE_TOL = 1e-6  # a bound is active when |λ| exceeds this share of the largest |λ| (and 1e-8)


@dataclass(frozen=True)
class Bounds:
    """The NLP's bounds: lbx, ubx (on w) and lbg, ubg (on g), as arrays."""

    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray


class NlpSensitivity:
    """The derivatives a solved NLP's sensitivity needs, built once per NLP.

    ``nlp``: {x, p, f, g} (MX or SX) as given to nlpsol; ``solver``: the IPOPT nlpsol built from it
    (its ``nlp_hess_l`` is the exact triu ∇²L used by IPOPT)."""

    def __init__(self, nlp: dict, solver: ca.Function):
        w, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
        lam = type(w).sym("lam_g", g.numel())
        lagrangian = f + ca.dot(lam, g)
        self._hess = solver.get_function("nlp_hess_l")
        self._jac_g = solver.get_function("nlp_jac_g")
        self._parts = ca.Function("sensitivity_parts", [w, p, lam],
                                  [ca.jacobian(ca.gradient(lagrangian, w), p), ca.jacobian(g, p),
                                   ca.gradient(f, w), ca.gradient(f, p)])
        self.n_w, self.n_g, self.n_p = w.numel(), g.numel(), p.numel()

    def directions(self, solution: dict, p: np.ndarray, bounds: Bounds, dp: np.ndarray,
                   dbounds: list[Bounds]) -> tuple[np.ndarray, np.ndarray]:
        """(Δw, Δf) along each direction: ``solution`` {x, lam_x, lam_g} of the NLP at parameters
        ``p``; ``bounds`` the bounds it was solved with; ``dp`` (n_p × k) the parameter changes and
        ``dbounds`` the k bound changes (each a Bounds of derivatives). Returns Δw (n_w × k) and Δf (k)."""
        w, lam_x, lam_g = (np.asarray(solution[k], float).ravel() for k in ("x", "lam_x", "lam_g"))
        H = _sparse(self._hess(w, p, 1.0, lam_g))
        H = H + sp.triu(H, 1).T  # the solver's Hessian is its upper triangle
        _, J = self._jac_g(w, p)
        J = _sparse(J)
        Lp, Gp, fw, fp = (np.asarray(v) for v in self._parts(w, p, lam_g))
        bx = _active(lam_x, bounds.lbx, bounds.ubx)
        bg = _active(lam_g, bounds.lbg, bounds.ubg)
        rows_x, rows_g = np.flatnonzero(bx), np.flatnonzero(bg)
        A = sp.vstack([sp.csr_matrix((np.ones(rows_x.size), (np.arange(rows_x.size), rows_x)),
                                     shape=(rows_x.size, self.n_w)), J[rows_g]]).tocsc()
        K = sp.bmat([[H, A.T], [A, None]], format="csc")
        dp = np.asarray(dp, float).reshape(self.n_p, -1)
        rhs = []
        for j, db in enumerate(dbounds):
            moved_x = np.where(bx[rows_x] > 0, db.ubx[rows_x], db.lbx[rows_x])
            moved_g = np.where(bg[rows_g] > 0, db.ubg[rows_g], db.lbg[rows_g])
            top = -(Lp @ dp[:, j])
            bottom = np.concatenate([moved_x, moved_g - Gp[rows_g] @ dp[:, j]])
            rhs.append(np.concatenate([top, bottom]))
        solution_kkt = spla.splu(K).solve(np.column_stack(rhs))
        dw = solution_kkt[: self.n_w]
        df = fw.ravel() @ dw + fp.ravel() @ dp
        return dw, np.asarray(df).ravel()


def _sparse(m) -> sp.csr_matrix:
    m = ca.DM(m)
    r, c = m.sparsity().get_triplet()
    return sp.csr_matrix((np.asarray(m.nonzeros(), float), (r, c)), shape=m.shape)


def _active(lam: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """+1 where the upper bound is active, −1 the lower one, 0 inactive (a fixed row: the sign of λ,
    +1 when λ = 0)."""
    tol = max(1e-8, ACTIVE_TOL * float(np.max(np.abs(lam), initial=0.0)))
    fixed = np.isfinite(lb) & (lb == ub)
    side = np.where(lam > tol, 1, np.where(lam < -tol, -1, 0))
    side = np.where(fixed & (side == 0), 1, side)
    side = np.where(~fixed & (side > 0) & ~np.isfinite(ub), 0, side)
    side = np.where(~fixed & (side < 0) & ~np.isfinite(lb), 0, side)
    return side
