"""Direct-collocation transcriptions of ẋ = f(x, u) on [0, tf] with N intervals (SX, for nlpsol).

Each transcription lays out decision variables for states and controls, the collocation defects,
a quadrature for running costs and the points where path constraints hold. Implemented:
trapezoidal, Hermite–Simpson (separated controls at midpoints) and Legendre–Gauss–Radau (LGR,
degree d per interval, orthogonal collocation).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from wheeliekit.errors import UnknownNameError


@dataclass
class Collocated:
    """A transcribed trajectory: variables, defects, quadrature weights and point times."""

    X: list
    """State SX vectors at the state nodes."""
    U: list
    """Control SX vectors at the control points."""
    x_time: np.ndarray
    """State node times as fractions of tf [-]."""
    u_time: np.ndarray
    """Control point times as fractions of tf [-]."""
    defects: list = field(default_factory=list)
    """SX expressions that must vanish."""
    points: list = field(default_factory=list)
    """(x, u, time fraction) where f and the path constraints hold."""
    weights: np.ndarray = None
    """Quadrature weights (fractions of tf) [-], one per entry of ``points``."""
    u_start: object = None
    """The control at t = 0 when it is not a control point (LGR)."""

    def samples(self) -> list:
        """(x, u, time fraction) at t = 0 and every collocation point, in time order."""
        if self.points[0][2] == 0.0:
            return list(self.points)
        return [(self.X[0], self.u_start, 0.0)] + list(self.points)

    def integral(self, L, tf) -> ca.SX:
        """∫ L(x, u) dt over [0, tf] by the transcription's own quadrature."""
        return tf * sum(w * L(x, u) for (x, u, _), w in zip(self.points, self.weights))

    def integral_terms(self, L, tf) -> list:
        """The quadrature's terms tf·wᵢ·L(xᵢ, uᵢ), one per point (their sum is ``integral``)."""
        return [tf * w * L(x, u) for (x, u, _), w in zip(self.points, self.weights)]

    def variables(self) -> ca.SX:
        """Every decision variable in one SX vector: the state nodes, then the control points."""
        return ca.vertcat(*self.X, *self.U)


def _sym(name, n, count):
    return [ca.SX.sym(f"{name}{k}", n) for k in range(count)]


def trapezoidal(f, nx, nu, N, tf) -> Collocated:
    """Trapezoidal collocation of ẋ = ``f``(x, u) (``nx`` states, ``nu`` controls) over
    ``tf`` (the duration [s]: a number or SX) with ``N`` intervals:
    x_{k+1} = x_k + h/2·(f_k + f_{k+1}); controls at the nodes."""
    X, U = _sym("x", nx, N + 1), _sym("u", nu, N + 1)
    h = tf / N
    F = [f(X[k], U[k]) for k in range(N + 1)]
    defects = [X[k + 1] - X[k] - h / 2 * (F[k] + F[k + 1]) for k in range(N)]
    grid = np.linspace(0, 1, N + 1)
    weights = np.full(N + 1, 1.0 / N)
    weights[[0, -1]] *= 0.5
    return Collocated(X, U, grid, grid, defects, [(X[k], U[k], grid[k]) for k in range(N + 1)], weights)


def hermite_simpson(f, nx, nu, N, tf) -> Collocated:
    """Separated Hermite–Simpson collocation of ẋ = ``f``(x, u) (``nx`` states, ``nu``
    controls) over ``tf`` (the duration [s]: a number or SX) with ``N`` intervals:
    states at the nodes, controls at the nodes and the interval midpoints."""
    X, U = _sym("x", nx, N + 1), _sym("u", nu, 2 * N + 1)
    h = tf / N
    F = [f(X[k], U[2 * k]) for k in range(N + 1)]
    defects, points, weights = [], [(X[0], U[0], 0.0)], [1.0 / (6 * N)]
    for k in range(N):
        xm = 0.5 * (X[k] + X[k + 1]) + h / 8 * (F[k] - F[k + 1])
        fm = f(xm, U[2 * k + 1])
        defects.append(X[k + 1] - X[k] - h / 6 * (F[k] + 4 * fm + F[k + 1]))
        points += [(xm, U[2 * k + 1], (k + 0.5) / N), (X[k + 1], U[2 * k + 2], (k + 1) / N)]
        weights += [4.0 / (6 * N), 1.0 / (6 * N)]
        if k < N - 1:
            weights[-1] *= 2.0  # node shared by two Simpson panels
    return Collocated(X, U, np.linspace(0, 1, N + 1), np.linspace(0, 1, 2 * N + 1), defects,
                      points, np.array(weights))


def _lagrange(nodes: np.ndarray, r: int) -> np.poly1d:
    """The r-th Lagrange basis polynomial on `nodes`."""
    basis = np.poly1d([1.0])
    for s, node in enumerate(nodes):
        if s != r:
            basis *= np.poly1d([1.0, -node]) / (nodes[r] - node)
    return basis


def radau(f, nx, nu, N, tf, degree: int = 3) -> Collocated:
    """LGR orthogonal collocation of ẋ = ``f``(x, u) (``nx`` states, ``nu`` controls)
    over ``tf`` (the duration [s]: a number or SX) with ``N`` intervals: per interval
    the start state and ``degree`` Radau points."""
    tau = np.append(0.0, ca.collocation_points(degree, "radau"))
    # D[j, r] = dℓ_r/dτ at τ_j; B[j] = Radau quadrature weight of point j (none at τ = 0)
    D = np.array([np.polyder(_lagrange(tau, r))(tau) for r in range(degree + 1)]).T
    B = np.append(0.0, [np.polyint(_lagrange(tau[1:], j))(1.0) for j in range(degree)])
    X = _sym("x", nx, N * degree + 1)
    U = _sym("u", nu, N * degree)
    h = tf / N
    defects, points, weights, u_time = [], [], [], []
    for k in range(N):
        xs = X[k * degree: (k + 1) * degree + 1]
        for j in range(1, degree + 1):
            t = (k + tau[j]) / N
            u = U[k * degree + j - 1]
            slope = sum(D[j, r] * xs[r] for r in range(degree + 1))
            defects.append(slope - h * f(xs[j], u))
            points.append((xs[j], u, t))
            weights.append(B[j] / N)
            u_time.append(t)
    x_time = np.append(0.0, np.array(u_time))
    # LGR has no control at τ = 0: extrapolate the first interval's control polynomial.
    u_start = sum(_lagrange(tau[1:], j)(0.0) * U[j] for j in range(degree))
    return Collocated(X, U, x_time, np.array(u_time), defects, points, np.array(weights), u_start)


TRANSCRIPTIONS = {"trapezoidal": trapezoidal, "hermite-simpson": hermite_simpson, "radau": radau}


def transcribe(method: str, f, nx: int, nu: int, N: int, tf, radau_degree: int = 3) -> Collocated:
    """Transcribe ẋ = ``f``(x, u) (``nx`` states, ``nu`` controls) over ``tf`` (the
    duration [s]: a number or SX) with ``N`` intervals by the named ``method``
    (trapezoidal, hermite-simpson, radau; ``radau_degree`` points per interval for
    radau). Returns a Collocated."""
    if method not in TRANSCRIPTIONS:
        raise UnknownNameError("transcription method", method, list(TRANSCRIPTIONS))
    if method == "radau":
        return radau(f, nx, nu, N, tf, degree=radau_degree)
    return TRANSCRIPTIONS[method](f, nx, nu, N, tf)
