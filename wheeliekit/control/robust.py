"""Controllers for a whole user population.

* ``design_robust``: state feedback with integral action minimising a guaranteed LQ cost over the
  vertices of a parameter box (LMI synthesis in cvxpy, X = P⁻¹, Y = K·X, solved by Clarabel), with the input bound |u| ≤ u_max
  as an ellipsoid constraint for initial states in the design set.
* ``design_scheduled``: LQR gains on a grid of user masses, interpolated linearly (the thesis's
  future work 3: load cells under the seat measure the mass).
Both return LinearController-compatible laws, so they run in every simulation, batch and table.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from wheeliekit.control.balance_fit import linear_model
from wheeliekit.control.design import LinearController, augment, design_lqr
from wheeliekit.control.lmi import LMIProblem, cached
from wheeliekit.control.modes import Mode
from wheeliekit.params.balance import BalanceParams


def _augmented(params: BalanceParams, mode: Mode):
    A, B = linear_model(params)
    idx = list(mode.states)
    return augment(A[np.ix_(idx, idx)], B[idx, :], mode.C)


# y = T x with T Tᵀ = ROBUST_SCALE·S/‖S‖: at 100 Clarabel solves every synthesis (Freerun, Indoor,
# Joystick; derived-fit and derived) to optimality. At 1 (cvxpy's own scaling alone) it ends the
# Joystick synthesis inaccurate on derived-fit (K₁₁ −610 instead of −154) and in NumericalError on
# derived, and Indoor derived-fit in NumericalError.
ROBUST_SCALE = 100.0


def _synthesis_problem(n: int, m: int, count: int, design_set: bool) -> LMIProblem:
    """Guaranteed-cost synthesis over ``count`` vertices (Aᵥ, Bᵥ) in X = Q⁻¹ ≽ 10⁻⁶·I, Y = K·X and
    W ≽ X⁻¹ ([[W, I], [I, X]] ≽ 0): min trace W subject to, per vertex,

        [[AᵥX + XAᵥᵀ + BᵥY + YᵀBᵥᵀ, X·Qs, Yᵀ·Rs], [Qs·X, −I, 0], [Rs·Y, 0, −I]] ≼ 0,

    and with ``design_set`` the design point x0 inside {xᵀX⁻¹x ≤ 1} and |u_j| ≤ u_max on it.
    Parameters "A", "B" (lists), "Qs" (n × n), "Rs" (m × m), "x0" (n × 1), "u_max2" (u_max²)."""
    W = cp.Variable((n, n), symmetric=True)
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    A = [cp.Parameter((n, n)) for _ in range(count)]
    B = [cp.Parameter((n, m)) for _ in range(count)]
    Qs, Rs = cp.Parameter((n, n)), cp.Parameter((m, m))
    parameters = {"A": A, "B": B, "Qs": Qs, "Rs": Rs}
    In, Im = np.eye(n), np.eye(m)
    constraints = [X >> 1e-6 * In, cp.bmat([[W, In], [In, X]]) >> 0]
    for Av, Bv in zip(A, B):
        top = Av @ X + X @ Av.T + Bv @ Y + Y.T @ Bv.T
        constraints.append(cp.bmat([[top, X @ Qs, Y.T @ Rs], [Qs @ X, -In, np.zeros((n, m))],
                                    [Rs @ Y, np.zeros((m, n)), -Im]]) << 0)
    if design_set:
        x0 = parameters["x0"] = cp.Parameter((n, 1))
        u_max2 = parameters["u_max2"] = cp.Parameter((1, 1), nonneg=True)
        constraints.append(cp.bmat([[np.ones((1, 1)), x0.T], [x0, X]]) >> 0)
        for j in range(m):
            constraints.append(cp.bmat([[u_max2, Y[j:j + 1]], [Y[j:j + 1].T, X]]) >> 0)
    problem = cp.Problem(cp.Minimize(cp.trace(W)), constraints)
    return LMIProblem(problem, parameters, {"W": W, "X": X, "Y": Y})


def design_robust(base: BalanceParams, mode: Mode, box: dict[str, tuple[float, float]], Q, R,
                  u_max: float = 24.0, x0_design=None) -> LinearController:
    """Guaranteed-cost state feedback with integral action over the box's vertices (LMIs).

    Parameters
    ----------
    base : BalanceParams
        The nominal chair and user.
    mode : Mode
        The operating mode (its states and integrators).
    box : dict
        name → (low, high) of the parameters varied, in their units (kg, m).
    Q, R : array_like
        LQ weights of the augmented state and of the inputs (V).
    u_max : float
        Input bound (V) imposed on the design set.
    x0_design : array_like, optional
        A point of the augmented state that must lie in the cost ellipsoid with |u| ≤ u_max on it.

    Returns the law u = −(K·x + Ki·ξ) as a LinearController; raises ValueError if the LMIs have no
    solution."""
    from scipy.linalg import cholesky, solve_continuous_are, sqrtm

    names = list(box)
    raw = [_augmented(base.model_copy(update=dict(zip(names, v))), mode)
           for v in itertools.product(*[box[n] for n in names])]
    # Condition the LMIs: work in y = T x with T from the nominal LQR's Riccati matrix.
    A0, B0 = _augmented(base, mode)
    S = solve_continuous_are(A0, B0, np.atleast_2d(Q), np.atleast_2d(R))
    T = cholesky(ROBUST_SCALE * S / np.linalg.norm(S, 2))
    Tinv = np.linalg.inv(T)
    A = np.array([T @ Av @ Tinv for Av, _ in raw])
    B = np.array([T @ Bv for _, Bv in raw])
    Q = Tinv.T @ np.atleast_2d(Q) @ Tinv
    n, m = B.shape[1:]
    Qs, Rs = np.real(sqrtm(np.atleast_2d(Q))), np.real(sqrtm(np.atleast_2d(R)))
    x0 = np.zeros(n) if x0_design is None else T @ np.asarray(x0_design, float)
    design_set = bool(x0.any())  # the design set {x0} inside the cost ellipsoid, and |u| ≤ u_max on it
    problem = cached(("robust_synthesis", n, m, len(A), design_set),
                     lambda: _synthesis_problem(n, m, len(A), design_set))
    values = {"A": A, "B": B, "Qs": Qs, "Rs": Rs}
    if design_set:
        values.update(x0=x0, u_max2=u_max ** 2)
    solution = problem.solve(values, scs_when_inconclusive=True)  # a design: SCS may finish it
    if not solution.found:
        raise ValueError(f"robust synthesis infeasible for box {box} ({solution.status})")
    Wv, Xv, Yv = (solution.values[k] for k in ("W", "X", "Y"))
    # u = Y X⁻¹ y = Y X⁻¹ T x; ours is u = −(K x + Ki ξ)
    K_hat = -(Yv @ np.linalg.inv(Xv)) @ T
    k = len(mode.states)
    return LinearController("robust", mode, K_hat[:, :k], K_hat[:, k:], np.linalg.eigvals(A0 - B0 @ K_hat),
                            meta={"box": {n_: list(b) for n_, b in box.items()}, "Q": np.diag(Q).tolist(),
                                  "R": np.diag(R).tolist(), "guaranteed_cost_trace": float(np.trace(Wv)),
                                  "status": solution.status})


@dataclass(frozen=True)
class ScheduledController:
    """LQR gains on a user-mass grid, interpolated; ``at(m4)`` is the law for one user."""

    mode: Mode
    """The operating mode: its fed-back states and integrated outputs."""
    masses: np.ndarray
    """The grid of user masses m4 [kg], increasing."""
    K_table: np.ndarray
    """K at each mass, (len(masses), 2, fed-back states) [V per unit of each state]."""
    Ki_table: np.ndarray
    """Ki at each mass, (len(masses), 2, integrators) [V per unit of each integrator]."""
    nominal: LinearController = field(repr=False)
    """The LQR of the nominal user (the design's base parameters): the law of ``output`` and ``integrator_rate``."""
    u_max: float = 24.0
    """Saturation of each motor voltage [V]."""
    Ts: float | None = None
    """Sampling period [s]; None for continuous time."""
    meta: dict = field(default_factory=dict)
    """The design's Q and R diagonals."""

    kind = "scheduled"

    @property
    def n_integrators(self) -> int:
        """How many integrators ξ the law carries (the columns of each Ki)."""
        return self.Ki_table.shape[2]

    def gains_at(self, m4: float):
        """(K, Ki) for a user of mass m4 [kg]: each gain interpolated linearly over the mass grid
        (held at the grid's ends)."""
        K = np.array([[np.interp(m4, self.masses, self.K_table[:, i, j]) for j in range(self.K_table.shape[2])]
                      for i in range(2)])
        Ki = np.array([[np.interp(m4, self.masses, self.Ki_table[:, i, j]) for j in range(self.Ki_table.shape[2])]
                       for i in range(2)])
        return K, Ki

    def at(self, m4: float) -> LinearController:
        """The law for a user of mass m4 [kg]: a LinearController with the interpolated gains and the
        nominal design's poles."""
        K, Ki = self.gains_at(m4)
        return LinearController("scheduled", self.mode, K, Ki, self.nominal.poles, self.Ts, self.u_max,
                                meta={"m4": m4})

    # The nominal user's law, for code that needs one controller (the point's law comes from at()).
    def output(self, x, r, z):
        """(saturated u, unsaturated u) [V] of the nominal user's law for the state ``x`` = (v, ω, θ̇3, θ3), the
        references ``r`` and the integrators ``z``; one user's law is ``at(m4)``."""
        return self.nominal.output(x, r, z)

    def integrator_rate(self, x, r, z, u_sat, u_raw):
        """ξ̇ of the nominal user's law, with its back-calculation anti-windup, for the state ``x``, the references
        ``r``, the integrators ``z`` and the voltages ``u_sat``, ``u_raw`` [V] of ``output``; one user's law is
        ``at(m4)``."""
        return self.nominal.integrator_rate(x, r, z, u_sat, u_raw)

    @property
    def K(self):
        """The nominal user's K (inputs × fed-back states)."""
        return self.nominal.K

    @property
    def Ki(self):
        """The nominal user's Ki (inputs × integrators)."""
        return self.nominal.Ki

    @property
    def poles(self):
        """Closed-loop poles of the nominal user's design model."""
        return self.nominal.poles

    def to_dict(self) -> dict:
        """The nominal law's dict with kind "scheduled", the mass grid [kg] and the K and Ki tables
        over it."""
        return {**self.nominal.to_dict(), "kind": "scheduled", "masses": self.masses.tolist(),
                "K_table": self.K_table.tolist(), "Ki_table": self.Ki_table.tolist()}


def design_scheduled(base: BalanceParams, mode: Mode, Q, R, masses=None, Ts: float | None = None) -> ScheduledController:
    """LQR (eq 5.37) at each mass of the grid (default 40–300 kg, 14 points).

    ``base``: the chair and user (the nominal law at its own m4); ``mode``: the operating mode; ``Q``, ``R``: the
    LQ weights of the augmented state and of the two voltages; ``masses`` [kg]: the grid of user masses m4;
    ``Ts`` [s]: a sampling period for discrete designs, None for continuous time. Returns a ScheduledController."""
    masses = np.linspace(40.0, 300.0, 14) if masses is None else np.asarray(masses, float)
    designs = []
    for m in masses:
        A, B = linear_model(base.model_copy(update={"m4": float(m)}))
        designs.append(design_lqr(A, B, mode, Q, R, Ts))
    A, B = linear_model(base)
    nominal = design_lqr(A, B, mode, Q, R, Ts)
    return ScheduledController(mode, masses, np.array([d.K for d in designs]), np.array([d.Ki for d in designs]),
                               nominal, Ts=Ts, meta={"Q": np.diag(Q).tolist(), "R": np.diag(R).tolist()})
