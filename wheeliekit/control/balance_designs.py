"""Named plants and designs of the self-balancing chair: ``design_balance(controller, mode, plant)``.

Plants: ``thesis-linear`` — the printed A, B of eq 4.63 (and eq 5.57 for the sliding mode);
``derived`` — our Lagrange model with the geometric inertias; ``derived-fit`` — the same model with
the inertias fitted to eq 4.63 (calibrated; control.balance_fit). The design specifications are the
thesis's: poles eqs 5.13–5.15, Bryson weights eqs 5.34–5.36, ρ = 24 V, ε = 0.01; ``dsmc`` is the
discrete sliding mode on the same surfaces (control.discrete_sliding_mode; Ts defaults to 20 ms).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from wheeliekit import reference_seed001 as printed
from wheeliekit.control.balance_fit import lumped, linear_model
from wheeliekit.control.design import design_lqr, design_pi
from wheeliekit.control.modes import mode as mode_named
from wheeliekit.control.sliding_mode import design_smc
from wheeliekit.errors import ParameterError, UnknownNameError
from wheeliekit.params.balance import BalanceParams, prototype_preset

PI_POLES = {  # eqs 5.13–5.15
    "freerun": (-50, -50, -5, -3, -3), "indoor": (-50, -7, -5, -3, -3),
    "joystick": (-50, -50, -7, -5, -3, -3)}
LQR_Q = {  # eqs 5.34–5.36 (diagonals); R = 0.001·I
    "freerun": (11.1, 1, 100, 100, 100), "indoor": (1, 11.1, 1, 100, 100),
    "joystick": (1, 11.1, 1, 100, 100, 100)}
LQR_R = 0.001
PLANTS = ("thesis-linear", "derived", "derived-fit")
CONTROLLERS = ("pi", "lqr", "smc", "dsmc", "robust", "scheduled")
ROBUST_BOX = {"m4": (60.0, 140.0), "l4": (0.3, 0.45)}  # the population the robust design covers
# Calibrated: fit_inertias(prototype_preset(), A, B of eq 4.63); `wheeliekit design --fit`.
FITTED_INERTIAS = {"wheel_spin": 0.019294, "yaw": 0.066221, "pitch": 0.107967}


def thesis_fit_params(base: BalanceParams | None = None) -> BalanceParams:
    """The prototype (``base``, default ``prototype_preset()``) with the three lumped inertias fitted to eq 4.63
    (calibrated: FITTED_INERTIAS [kg·m²])."""
    fitted = lumped(base or prototype_preset(), **FITTED_INERTIAS)
    return fitted.model_copy(update={"name": "thesis-fit"})


def plant_params(plant: str) -> BalanceParams:
    """Parameters of a derived plant (``derived`` or ``derived-fit``)."""
    if plant == "derived":
        return prototype_preset()
    if plant == "derived-fit":
        return thesis_fit_params()
    raise UnknownNameError("nonlinear plant", plant, ["derived", "derived-fit"])


def linear_plant(plant: str, params: BalanceParams | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of eq 4.63's form for a named plant (params override the derived plants' set)."""
    if plant == "thesis-linear":
        return printed.A_EQ_4_63["value"].copy(), printed.B_EQ_4_63["value"].copy()
    if plant not in PLANTS:
        raise UnknownNameError("plant", plant, list(PLANTS))
    return linear_model(params or plant_params(plant))


def design_balance(controller: str, mode: str, plant: str = "derived", Ts: float | None = None,
                   params: BalanceParams | None = None):
    """The thesis's PI, LQR or sliding-mode design for a mode on a plant; Ts for discrete (the
    discrete sliding mode is designed for Ts, 20 ms when not given).

    ``controller``: one of CONTROLLERS (pi, lqr, smc, dsmc, robust, scheduled); ``mode``: freerun, indoor or
    joystick; ``plant``: one of PLANTS; ``Ts`` [s]: the sampling period, in (0, 0.5] (None: continuous time);
    ``params``: the chair and user of a derived plant (default the plant's own set; the robust and scheduled designs
    need a derived plant or ``params``). Returns the law, u the two motor voltages [V]: a LinearController (pi,
    lqr, robust), a SlidingModeController, a DiscreteSlidingModeController or a ScheduledController."""
    if controller not in CONTROLLERS:
        raise UnknownNameError("controller", controller, list(CONTROLLERS))
    md = mode_named(mode)
    if Ts is not None and not 0.0 < Ts <= 0.5:
        raise ParameterError("--discrete", Ts, "a sampling period in (0, 0.5] s")
    A, B = linear_plant(plant, params)
    if controller == "dsmc":
        from wheeliekit.control.discrete_sliding_mode import DEFAULT_TS, design_dsmc
        Ts = DEFAULT_TS if Ts is None else Ts
    if controller == "pi":
        return design_pi(A, B, md, PI_POLES[mode], Ts)
    lqr = design_lqr(A, B, md, np.diag(LQR_Q[mode]), LQR_R * np.eye(2), Ts)
    if controller == "lqr":
        return lqr
    if controller in ("robust", "scheduled"):
        from wheeliekit.control.robust import design_robust, design_scheduled
        base = params or (plant_params(plant) if plant != "thesis-linear" else None)
        if base is None:
            raise ParameterError("plant", plant, "a derived plant (robust and scheduled designs vary "
                                 "the parameters)")
        Q, R = np.diag(LQR_Q[mode]), LQR_R * np.eye(2)
        if controller == "scheduled":
            return design_scheduled(base, md, Q, R, Ts=Ts)
        robust = design_robust(base, md, ROBUST_BOX, Q, R)
        return robust if Ts is None else replace(robust, Ts=Ts, meta={**robust.meta, "note": "sampled"})
    reduced = None
    if plant == "thesis-linear":
        reduced = (printed.SMC_REDUCED_A_EQ_5_57["value"], printed.SMC_REDUCED_B_EQ_5_57["value"])
    if controller == "dsmc":  # ω by the discrete LQR's PI
        return design_dsmc(A, B, md, lqr, Ts, reduced_AB=reduced)
    omega = design_lqr(A, B, md, np.diag(LQR_Q[mode]), LQR_R * np.eye(2))  # ω by the LQR's PI
    smc = design_smc(A, B, md, omega, reduced_AB=reduced)
    if Ts is None:
        return smc
    return replace(smc, Ts=Ts, meta={**smc.meta, "note": "continuous design, sampled with ZOH"})
