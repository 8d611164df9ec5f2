"""Stability certificates of the self-balancing chair (seed 001) over a parameter box.

The closed loop of any controller is linearised at the upright equilibrium (plant by CasADi
Jacobians, the controller law by central differences, so PI, LQR, the sliding mode's boundary
layer and the robust and scheduled laws alike), then certified by ``robustness.lyapunov``.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from wheeliekit.models.balance import W_NAMES, plant, to_vector
from wheeliekit.params.balance import BalanceParams
from wheeliekit.robustness.lyapunov import (Certificate, certified_interval_end, certify_systems,
                                            largest_certified_box)


LIMIT_TOL = 0.01  # bisection tolerance of a certified parameter limit, × the nominal value


def controller_gains(controller) -> tuple[np.ndarray, np.ndarray]:
    """(∂u/∂x over the full x = (v, ω, θ̇3, θ3), ∂u/∂ξ) at the origin, by central differences (V per unit),
    of the balance law ``controller`` (its unsaturated output, references zero)."""
    nz = controller.n_integrators
    r = np.zeros(len(controller.mode.outputs))
    h = 1e-7

    def u(x, z):
        return controller.output(x, r, z)[1]

    Gx = np.column_stack([(u(h * e, np.zeros(nz)) - u(-h * e, np.zeros(nz))) / (2 * h) for e in np.eye(4)])
    Gz = np.column_stack([(u(np.zeros(4), h * e) - u(np.zeros(4), -h * e)) / (2 * h) for e in np.eye(nz)])
    return Gx, Gz


def integrator_output_matrix(controller) -> np.ndarray:
    """ξ̇ = −M·x (+ r): rows pick the integrated outputs of ``controller`` (its mode's; for the sliding
    mode: its own, then ω). Returns M, nξ × 4 over x = (v, ω, θ̇3, θ3)."""
    outputs = list(getattr(controller, "integrated", ())) + [1] if hasattr(controller, "integrated") \
        else list(controller.mode.outputs)
    return np.array([[1.0 if j == i else 0.0 for j in range(4)] for i in outputs])


@lru_cache(maxsize=None)
def _jacobians() -> ca.Function:
    """(x, u, p) ↦ (∂f/∂x, ∂f/∂u) of the chair, disturbances off (built once, p symbolic)."""
    model = plant(False)
    x, u, p = ca.SX.sym("x", 4), ca.SX.sym("u", 2), ca.SX.sym("p", model.size1_in(2))
    f = model(x, u, p, ca.DM.zeros(len(W_NAMES)))
    return ca.Function("balance_linearisation", [x, u, p], [ca.jacobian(f, x), ca.jacobian(f, u)])


def upright_model(params: BalanceParams) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) at upright rest as ``balance_fit.linear_model`` gives them (rolling resistance off,
    §4.8), from one Jacobian function instead of one built per chair: the chair ``params`` (its f_R
    ignored), x = (v, ω, θ̇3, θ3), u the two motor voltages [V]."""
    A, B = _jacobians()(np.zeros(4), np.zeros(2), to_vector(params.model_copy(update={"f_R": 0.0})))
    return np.asarray(A), np.asarray(B)


def _close(A, B, Gx, Gz, Cz) -> np.ndarray:
    nz = Gz.shape[1]
    return np.block([[A + B @ Gx, B @ Gz], [-Cz, np.zeros((nz, nz))]])


def closed_loop(controller, params: BalanceParams) -> np.ndarray:
    """Linearised closed loop in (v, ω, θ̇3, θ3, ξ) at the upright equilibrium, unsaturated: the chair
    ``params`` (upright_model) under the gains of the law ``controller`` (controller_gains)."""
    return _close(*upright_model(params), *controller_gains(controller), integrator_output_matrix(controller))


def law_for(controller, params: BalanceParams):
    """The linear law acting on the chair ``params``: a mass-scheduled ``controller``'s gains at its
    m4 [kg]; any other controller itself."""
    return controller.at(params.m4) if hasattr(controller, "at") else controller


def loop_of(controller, base: BalanceParams):
    """values ↦ the closed loop of ``controller`` on ``base`` with those values set; a fixed law's
    gains are computed once (a scheduled law's at each chair's mass)."""
    fixed = None if hasattr(controller, "at") else (*controller_gains(controller),
                                                     integrator_output_matrix(controller))

    def system(values: dict) -> np.ndarray:
        params = base.model_copy(update=values)
        if fixed is None:
            return closed_loop(law_for(controller, params), params)
        return _close(*upright_model(params), *fixed)
    return system


def certify_box(controller, base: BalanceParams, box: dict[str, tuple[float, float]], points: int = 5,
                alpha_max: float = 5.0, iterations: int = 10, hull: bool = True) -> Certificate:
    """Common-Lyapunov certificate over ``box`` (e.g. {"m4": (60, 120), "l4": (0.3, 0.45)}, kg and m) of
    ``controller``'s linearised closed loop on the chair ``base`` with the box's values set; ``points``,
    ``alpha_max`` [1/s], ``iterations`` and ``hull`` as in ``lyapunov.certify_systems``."""
    return certify_systems(loop_of(controller, base), box, points, alpha_max, iterations, hull)


def largest_box(controller, base: BalanceParams, half_widths: dict[str, float], scale_max: float = 4.0,
                tol: float = 0.05, points: int = 4):
    """Largest certified box nominal ± s·half_width (bisection on s); returns (s, certificate).

    ``controller`` on the chair ``base`` (nominal: its values); ``half_widths``: {name: half-width} of
    BalanceParams fields in their units; ``scale_max``: the largest s tried [-]; ``tol``: the
    bisection's tolerance on s [-]; ``points``: grid values per parameter (6 decay-rate bisections)."""
    nominal = {n: float(getattr(base, n)) for n in half_widths}
    return largest_certified_box(lambda box: certify_box(controller, base, box, points, iterations=6),
                                 nominal, half_widths, scale_max, tol)


def certified_parameter_limit(controller, base: BalanceParams, name: str, end: float,
                              tol: float | None = None, points: int = 6) -> float:
    """Largest b such that the linear closed loop of ``controller`` on the chair ``base`` is certified
    (common P, α = 0) for every value of ``name`` in [nominal, b], searched up to ``end`` by bisection
    to ``tol`` (default LIMIT_TOL × |nominal|; both in the parameter's unit) on a grid of ``points``
    values; NaN if not even a small interval is."""
    start = float(getattr(base, name))
    tol = tol if tol is not None else LIMIT_TOL * abs(start)
    system = loop_of(controller, base)  # a common P at all (α = 0) is all the limit needs
    return certified_interval_end(lambda box: certify_systems(system, box, points, iterations=0, hull=False),
                                  name, start, end, tol)
