"""Controllers for a whole user population (issue "Robustness you can certify", part 3).

* ``design_robust``: state feedback with integral action minimising a guaranteed LQ cost over the
  vertices of a parameter box (LMI synthesis, Q = P⁻¹, Y = K·Q), with the input bound |u| ≤ u_max
  as an ellipsoid constraint for initial states in the design set.
* ``design_scheduled``: LQR gains on a grid of user masses, interpolated linearly (the thesis's
  future work 3: load cells under the seat measure the mass).
Both return LinearController-compatible laws, so they run in every simulation, batch and table.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from wheeliekit.control.balance_fit import linear_model
from wheeliekit.control.design import LinearController, augment, design_lqr
from wheeliekit.control.modes import Mode
from wheeliekit.control.conic import bmat, solve_lmis, variables
from wheeliekit.params.balance import BalanceParams


def _augmented(params: BalanceParams, mode: Mode):
    A, B = linear_model(params)
    idx = list(mode.states)
    return augment(A[np.ix_(idx, idx)], B[idx, :], mode.C)


# y = T x with T Tᵀ = ROBUST_SCALE·S/‖S‖: Clarabel solves the Joystick synthesis (derived-fit,
# four vertices) to optimality at 100, and ends in NumericalError at 1 (SCS then returns an
# inaccurate point whose gains let a 140 kg user fall); Freerun and Indoor solve at both.
ROBUST_SCALE = 100.0


def design_robust(base: BalanceParams, mode: Mode, box: dict[str, tuple[float, float]], Q, R,
                  u_max: float = 24.0, x0_design=None) -> LinearController:
    """Guaranteed-cost state feedback over the box's vertices (LMIs, every vertex in one batch)."""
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
    W, X, Y = variables(("sym", n), ("sym", n), ("full", m, n))
    top = A @ X + X @ np.swapaxes(A, 1, 2) + B @ Y + Y.T @ np.swapaxes(B, 1, 2)
    cost = bmat([[top, X @ Qs, Y.T @ Rs], [Qs @ X, -np.eye(n), np.zeros((n, m))],
                 [Rs @ Y, np.zeros((m, n)), -np.eye(m)]])
    psd = [X - 1e-6 * np.eye(n), bmat([[W, np.eye(n)], [np.eye(n), X]]), -cost]
    x0 = np.zeros(n) if x0_design is None else T @ np.asarray(x0_design, float)
    if x0.any():  # the design set {x0} inside the cost ellipsoid, and |u| ≤ u_max on it
        psd.append(bmat([[np.ones((1, 1)), x0[None, :]], [x0[:, None], X]]))
        for j in range(m):
            psd.append(bmat([[np.array([[u_max ** 2]]), Y[j:j + 1]], [Y[j:j + 1].T, X]]))
    solution = solve_lmis(W.trace(), psd, scs_when_inconclusive=True)  # a design: SCS may finish it
    if not solution.found:
        raise ValueError(f"robust synthesis infeasible for box {box} ({solution.status})")
    Xv, Yv = X.value(solution.x), Y.value(solution.x)
    # u = Y X⁻¹ y = Y X⁻¹ T x; ours is u = −(K x + Ki ξ)
    K_hat = -(Yv @ np.linalg.inv(Xv)) @ T
    k = len(mode.states)
    return LinearController("robust", mode, K_hat[:, :k], K_hat[:, k:], np.linalg.eigvals(A0 - B0 @ K_hat),
                            meta={"box": {n_: list(b) for n_, b in box.items()}, "Q": np.diag(Q).tolist(),
                                  "R": np.diag(R).tolist(),
                                  "guaranteed_cost_trace": float(W.trace().value(solution.x)[0, 0]),
                                  "status": solution.status})


@dataclass(frozen=True)
class ScheduledController:
    """LQR gains on a user-mass grid, interpolated; ``at(m4)`` is the law for one user."""

    mode: Mode
    masses: np.ndarray
    K_table: np.ndarray  # (len(masses), 2, states)
    Ki_table: np.ndarray  # (len(masses), 2, integrators)
    nominal: LinearController = field(repr=False)
    u_max: float = 24.0
    Ts: float | None = None
    meta: dict = field(default_factory=dict)

    kind = "scheduled"

    @property
    def n_integrators(self) -> int:
        return self.Ki_table.shape[2]

    def gains_at(self, m4: float):
        K = np.array([[np.interp(m4, self.masses, self.K_table[:, i, j]) for j in range(self.K_table.shape[2])]
                      for i in range(2)])
        Ki = np.array([[np.interp(m4, self.masses, self.Ki_table[:, i, j]) for j in range(self.Ki_table.shape[2])]
                       for i in range(2)])
        return K, Ki

    def at(self, m4: float) -> LinearController:
        K, Ki = self.gains_at(m4)
        return LinearController("scheduled", self.mode, K, Ki, self.nominal.poles, self.Ts, self.u_max,
                                meta={"m4": m4})

    # The nominal user's law, for code that needs one controller (the point's law comes from at()).
    def output(self, x, r, z):
        return self.nominal.output(x, r, z)

    def integrator_rate(self, x, r, z, u_sat, u_raw):
        return self.nominal.integrator_rate(x, r, z, u_sat, u_raw)

    @property
    def K(self):
        return self.nominal.K

    @property
    def Ki(self):
        return self.nominal.Ki

    @property
    def poles(self):
        return self.nominal.poles

    def to_dict(self) -> dict:
        return {**self.nominal.to_dict(), "kind": "scheduled", "masses": self.masses.tolist(),
                "K_table": self.K_table.tolist(), "Ki_table": self.Ki_table.tolist()}


def design_scheduled(base: BalanceParams, mode: Mode, Q, R, masses=None, Ts: float | None = None) -> ScheduledController:
    """LQR (eq 5.37) at each mass of the grid (default 40–300 kg, 14 points)."""
    masses = np.linspace(40.0, 300.0, 14) if masses is None else np.asarray(masses, float)
    designs = []
    for m in masses:
        A, B = linear_model(base.model_copy(update={"m4": float(m)}))
        designs.append(design_lqr(A, B, mode, Q, R, Ts))
    A, B = linear_model(base)
    nominal = design_lqr(A, B, mode, Q, R, Ts)
    return ScheduledController(mode, masses, np.array([d.K for d in designs]), np.array([d.Ki for d in designs]),
                               nominal, Ts=Ts, meta={"Q": np.diag(Q).tolist(), "R": np.diag(R).tolist()})
