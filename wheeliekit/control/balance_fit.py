"""Inertias that make the derived model's linearisation reproduce the printed eq 4.63.

The thesis never prints its 24 inertias. Fitting three lumped ones — the wheels' spin inertia,
the yaw inertia of chassis + user and their pitch inertia — to the printed A and B shows what the
thesis must have used: nearly point masses (docs/explanations/seed001.md, "The 24 inertias").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from wheeliekit.control.linearise import linearise
from wheeliekit.models.balance import W_NAMES, plant, to_vector
from wheeliekit.params.balance import BalanceParams

FIT_ENTRIES = (("A", 0, 0), ("A", 0, 3), ("A", 1, 1), ("A", 2, 0), ("A", 2, 3),
               ("B", 0, 0), ("B", 1, 0), ("B", 2, 0))


def linear_model(params: BalanceParams, inductance: bool = False):
    """(A, B) of ``params`` at the upright equilibrium with every disturbance and Coulomb term off (§4.8):
    x = (v, ω, θ̇3, θ3) (eq 4.62), with ``inductance`` also the motor currents (i1, i2) [A] (eq 4.51); u = the two
    motor voltages [V]."""
    quiet = params.model_copy(update={"f_R": 0.0})
    n = 6 if inductance else 4
    return linearise(plant(inductance), np.zeros(n), np.zeros(2), to_vector(quiet),
                     np.zeros(len(W_NAMES)))


def lumped(params: BalanceParams, wheel_spin: float, yaw: float, pitch: float) -> BalanceParams:
    """Spread three lumped inertias over the bodies of ``params`` (wheels: thin-disc rule; chassis/user: halves):
    ``wheel_spin`` [kg·m²] of each wheel about its axle (Iy1, Iy2; Ix and Iz half of it), ``yaw`` and ``pitch``
    [kg·m²] of chassis + user about z and y (Iz3 = Iz4 = yaw/2, Iy3 = Iy4 = pitch/2)."""
    return params.model_copy(update={
        "Iy1": wheel_spin, "Iy2": wheel_spin, "Ix1": wheel_spin / 2, "Ix2": wheel_spin / 2,
        "Iz1": wheel_spin / 2, "Iz2": wheel_spin / 2, "Iz3": yaw / 2, "Iz4": yaw / 2,
        "Iy3": pitch / 2, "Iy4": pitch / 2})


@dataclass(frozen=True)
class InertiaFit:
    """The three inertias fitted to eq 4.63's A, B (kg·m²) and the fit's largest relative error [-]."""

    wheel_spin: float
    """Spin inertia of one wheel about its axle [kg·m²]."""
    yaw: float
    """Yaw inertia of chassis + user, about z [kg·m²]."""
    pitch: float
    """Pitch inertia of chassis + user, about y [kg·m²]."""
    max_rel_error: float
    """Largest relative error over the entries of FIT_ENTRIES [-]."""

    def to_dict(self) -> dict:
        """The three inertias [kg·m²] and the fit's largest relative error [-], named as the fields."""
        return dict(self.__dict__)


def fit_inertias(params: BalanceParams, A_printed, B_printed) -> InertiaFit:
    """The three lumped inertias (``lumped``) for which ``linear_model(params)`` best reproduces the printed
    ``A_printed`` (4 × 4) and ``B_printed`` (4 × 2) of eq 4.63: least squares on log-ratios of the entries in
    FIT_ENTRIES (B: the two motors' mean). Returns an InertiaFit."""
    A_printed, B_printed = np.asarray(A_printed), np.asarray(B_printed)
    B_mean = np.column_stack([np.abs(B_printed).mean(axis=1) * np.sign(B_printed[:, 0])] * 2)
    target = {"A": A_printed, "B": B_mean}

    def residuals(logs):
        A, B = linear_model(lumped(params, *np.exp(logs)))
        ours = {"A": A, "B": B}
        return [np.log(ours[m][i, j] / target[m][i, j]) for m, i, j in FIT_ENTRIES]

    sol = least_squares(residuals, np.log([0.164, 8.5, 12.5]))
    err = float(np.max(np.abs(np.expm1(residuals(sol.x)))))
    return InertiaFit(*map(float, np.exp(sol.x)), err)
