"""Fits of raw chair measurements, each with its standard uncertainty (seed 000 §3.3).

* Masses: the means of the load-cell readings; frame = without wheels, one wheel = (with − without)/n.
  Each mean's variance is s²/n (s the readings' spread, 0 for one reading) plus resolution²/12.
* Centre of mass: the least-squares intersection c of the plumb lines, min Σ (n_i·(c − a_i))² over
  lines through a_i with unit normals n_i. Its covariance propagates the marked points' σ (first
  order, central differences) and is scaled by the Birge ratio √(χ²/dof) when three or more lines
  scatter more than the points' σ explains.
* Inertia: a compound pendulum at finite amplitude θ0 (eq 51 without the small-angle step of eq 52):
  T = 4·√(J_p/(g·Σm·d))·K(sin²(θ0/2)), J_p = J + M_b·d_b² + Σ m_a·d_a² about the pivot, K the
  complete elliptic integral of the first kind. J is fitted to every trial's mean period at once
  (weighted least squares); its σ adds the fit's and, to first order, that of the masses and
  distances. Each trial's small-angle value (eq 56) is kept beside it, to show the amplitude's bias.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.special import ellipk

from wheeliekit.measure.spec import CentreOfMass, InertiaExperiment, Masses


@dataclass(frozen=True)
class Estimate:
    """A fitted ``value`` and its standard uncertainty ``sigma``, both in ``unit``."""

    value: float
    sigma: float
    unit: str

    def to_dict(self) -> dict:
        """{value, sigma, unit}."""
        return {"value": self.value, "sigma": self.sigma, "unit": self.unit}


def _mean(readings: list[float], resolution: float) -> Estimate:
    x = np.asarray(readings, float)
    spread = float(x.std(ddof=1)) if x.size > 1 else 0.0
    return Estimate(float(x.mean()), math.sqrt(spread ** 2 / x.size + resolution ** 2 / 12.0), "kg")


def fit_masses(m: Masses) -> dict[str, Estimate]:
    """chair.frame_mass and chair.wheel_mass [kg] from the load-cell readings ``m`` (module docstring)."""
    with_, without = _mean(m.with_wheels, m.resolution), _mean(m.without_wheels, m.resolution)
    wheel = Estimate((with_.value - without.value) / m.wheels, math.hypot(with_.sigma, without.sigma) / m.wheels, "kg")
    return {"chair.frame_mass": without, "chair.wheel_mass": wheel}


def _normals(lines: np.ndarray) -> np.ndarray:
    d = (lines[:, 1] - lines[:, 0]) / np.linalg.norm(lines[:, 1] - lines[:, 0], axis=1)[:, None]
    return np.column_stack([-d[:, 1], d[:, 0]])


def intersect(lines: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(c, residuals): the least-squares intersection of lines (k × 2 × 2: two points each) and each
    line's signed distance from it (same unit as the points)."""
    a = lines[:, 0]
    n = _normals(lines)
    N = np.einsum("ki,kj->ij", n, n)
    rhs = np.einsum("ki,kj,kj->i", n, n, a)
    if np.linalg.cond(N) > 1e8:
        raise ValueError("centre_of_mass: the plumb lines are parallel; hang the frame from points that are "
                         "not in line with its centre of mass")
    c = np.linalg.solve(N, rhs)
    return c, np.einsum("ki,ki->k", n, c - a)


@dataclass(frozen=True)
class CentreFit:
    """The frame's centre of mass: ``x``, ``y`` [m] forward of and above the hip, their 2 × 2
    ``covariance`` [m²], the intersection ``point`` in the drawing's unit, each line's ``residuals``
    [unit] and the ``birge`` ratio applied (1: the points' σ explain the scatter)."""

    x: Estimate
    y: Estimate
    covariance: np.ndarray
    point: np.ndarray
    residuals: np.ndarray
    birge: float


def fit_centre_of_mass(c: CentreOfMass) -> CentreFit:
    """The frame's centre of mass from the plumb lines of ``c`` (module docstring), in the chair's
    parameters' frame: x forward of the hip, y above it [m]."""
    lines = np.asarray(c.lines, float)
    point, residuals = intersect(lines)
    flat = lines.ravel()
    jac = np.zeros((2, flat.size))
    h = 1e-6 * max(1.0, float(np.abs(flat).max()))
    for i in range(flat.size):
        up, down = flat.copy(), flat.copy()
        up[i] += h
        down[i] -= h
        jac[:, i] = (intersect(up.reshape(lines.shape))[0] - intersect(down.reshape(lines.shape))[0]) / (2 * h)
    dof = len(lines) - 2
    chi2 = float(np.sum(residuals ** 2))
    birge = 1.0
    if c.point_sigma > 0:
        cov = c.point_sigma ** 2 * jac @ jac.T
        if dof > 0:
            birge = max(1.0, math.sqrt(chi2 / c.point_sigma ** 2 / dof))
            cov = cov * birge ** 2
    elif dof > 0:  # no σ given: the lines' own scatter, s² = Σr²/dof, through (Σ n·nᵀ)⁻¹
        n = _normals(lines)
        cov = chi2 / dof * np.linalg.inv(np.einsum("ki,kj->ij", n, n))
    else:
        cov = np.zeros((2, 2))
    sign = -1.0 if c.y_down else 1.0
    rel = np.array([point[0] - c.hip[0], sign * (point[1] - c.hip[1])])
    to_m = np.diag([c.scale, sign * c.scale])
    cov_m = to_m @ cov @ to_m.T + np.outer(rel, rel) * c.scale_sigma ** 2
    xy = rel * c.scale
    return CentreFit(Estimate(float(xy[0]), math.sqrt(cov_m[0, 0]), "m"),
                     Estimate(float(xy[1]), math.sqrt(cov_m[1, 1]), "m"), cov_m, point, residuals, birge)


def period(J_pivot: float, moment: float, amplitude: float, g: float) -> float:
    """The period [s] of a compound pendulum of inertia ``J_pivot`` [kg·m²] about its pivot, static
    moment ``moment`` = Σ m·d [kg·m] and amplitude [rad]: 4·√(J_p/(g·moment))·K(sin²(θ0/2))."""
    return 4.0 * math.sqrt(J_pivot / (g * moment)) * float(ellipk(math.sin(amplitude / 2.0) ** 2))


def small_angle_inertia(T: float, m: float, d: float, g: float) -> float:
    """Eq 56: J = (g·T²/4π² − d)·m·d [kg·m²], the inertia the small-angle period formula gives for a
    mass m [kg] at d [m] swinging with period T [s]."""
    return (g * T ** 2 / (4 * math.pi ** 2) - d) * m * d


@dataclass(frozen=True)
class InertiaFit:
    """The fitted ``inertia`` of ``parameter`` (about the body's centre of mass, or the pivot), each
    trial's ``measured`` mean period [s] with its ``measured_sigma``, the ``model``'s period [s], each
    trial's ``small_angle`` reading (eq 56) [kg·m²] and its ``amplitudes_deg`` [°]."""

    parameter: str
    inertia: Estimate
    measured: np.ndarray
    measured_sigma: np.ndarray
    model: np.ndarray
    small_angle: np.ndarray
    amplitudes_deg: np.ndarray


def _trial_means(e: InertiaExperiment) -> tuple[np.ndarray, np.ndarray]:
    means, sigmas = [], []
    for t in e.trials:
        x = np.asarray(t.periods, float)
        if e.period_sigma is not None:
            s = e.period_sigma / math.sqrt(x.size)
        elif x.size > 1:
            s = float(x.std(ddof=1)) / math.sqrt(x.size)
        else:
            s = 0.0
        means.append(float(x.mean()))
        sigmas.append(s)
    sigmas = np.asarray(sigmas)
    if not np.any(sigmas > 0):
        sigmas = np.full(len(means), 1e-3)  # one period each and no period_sigma: equal weights
    return np.asarray(means), np.where(sigmas > 0, sigmas, sigmas[sigmas > 0].min())


def _solve_inertia(e: InertiaExperiment, g: float, Mb: float, db: float, ma: np.ndarray, da: np.ndarray,
                   T: np.ndarray, sT: np.ndarray) -> tuple[float, float, np.ndarray]:
    theta = np.radians([t.amplitude_deg for t in e.trials])
    offset = Mb * db ** 2 + ma * da ** 2  # parallel-axis terms about the pivot
    moment = Mb * db + ma * da
    pivot_only = e.about == "pivot"

    def model(J):
        Jp = J + (0.0 if pivot_only else Mb * db ** 2) + ma * da ** 2
        return np.array([period(Jp[i] if np.ndim(Jp) else Jp, moment[i], theta[i], g) for i in range(len(T))])

    guess = max(1e-6, float(np.median(g * T ** 2 * moment / (4 * math.pi ** 2) - offset)))
    fit = least_squares(lambda J: (model(J[0]) - T) / sT, [guess], bounds=([1e-9], [np.inf]), x_scale=[guess])
    J = float(fit.x[0])
    jac = fit.jac[:, 0]
    dof = len(T) - 1
    chi2 = float(np.sum(fit.fun ** 2))
    scale = max(1.0, math.sqrt(chi2 / dof)) if dof > 0 else 1.0
    return J, scale / math.sqrt(float(jac @ jac)), model(J)


def fit_inertia(e: InertiaExperiment, g: float) -> InertiaFit:
    """The body's inertia from the oscillation trials of ``e`` at gravity ``g`` [m/s²] (module
    docstring): about its centre of mass
    (``about = "centre"``) or about the pivot; the σ adds the fit's (scaled by the Birge ratio) and the
    first-order effect of the masses' and distances' σ."""
    ma = np.array([t.added_mass for t in e.trials])
    da = np.array([t.added_distance for t in e.trials])
    T, sT = _trial_means(e)
    J, s_fit, model = _solve_inertia(e, g, e.body_mass, e.body_distance, ma, da, T, sT)
    variance = s_fit ** 2
    for which, sigma in (("Mb", e.body_mass_sigma), ("db", e.body_distance_sigma),
                         ("ma", e.added_mass_sigma), ("da", e.added_distance_sigma)):
        if sigma == 0.0:
            continue
        h = 1e-3 * sigma
        moved = []
        for step in (h, -h):
            args = {"Mb": e.body_mass, "db": e.body_distance, "ma": ma, "da": da}
            args[which] = args[which] + step
            moved.append(_solve_inertia(e, g, args["Mb"], args["db"], args["ma"], args["da"], T, sT)[0])
        variance += ((moved[0] - moved[1]) / (2 * h) * sigma) ** 2
    moment = e.body_mass * e.body_distance + ma * da
    small = g * T ** 2 * moment / (4 * math.pi ** 2)  # J_p of the small-angle period (eq 52)
    small = small - (0.0 if e.about == "pivot" else e.body_mass * e.body_distance ** 2) - ma * da ** 2
    return InertiaFit(e.parameter, Estimate(J, math.sqrt(variance), "kg·m²"), T, sT, model, small,
                      np.array([t.amplitude_deg for t in e.trials]))
