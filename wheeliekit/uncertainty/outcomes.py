"""Outcomes with their first-order standard deviations: the lift-off torque (eq 62), the tipping
angles, the minimum-effort lift-off (J, peak torque, t_final) and a fitting table's verdicts as
probabilities.

Closed-form outcomes are differentiated by central differences of the exact functions
(uncertainty.propagate); the lift-off by the solved NLP's own sensitivity (LiftoffProblem.sensitivity,
ocp.sensitivity), with the composition from parameters to the model's coefficients differenced
centrally. A verdict "y ≤ limit" becomes P = Φ((limit − ȳ)/σ_y): the first-order normal reading,
checked against sampling in the tests.
"""

from __future__ import annotations

import math

import numpy as np

from wheeliekit.models import compose
from wheeliekit.models.liftoff_torque import liftoff_torque_of
from wheeliekit.models.stability import stability_of, static_stability
from wheeliekit.uncertainty.propagate import STEP_SHARE, first_order, gradient, standard_deviation, with_values
from wheeliekit.uncertainty.spec import Uncertainty


def torque_outcome(params) -> dict:
    """τ_nf [N·m] and x_nf [m/s²] of the parameter set ``params`` (eqs 62, 42)."""
    t = liftoff_torque_of(compose(params))
    return {"tau_liftoff": float(t.tau_liftoff), "accel_liftoff": float(t.accel_liftoff)}


def stability_outcome(params, trunk_lean: float = 0.0) -> dict:
    """The rearward and forward tipping angles [°] of ``params`` at trunk lean ``trunk_lean`` [rad]."""
    s = static_stability(params, trunk_lean)
    return {"rear_tip_deg": float(s.rear_tip_deg), "forward_tip_deg": float(s.forward_tip_deg)}


def liftoff_torque_uncertainty(params, unc: Uncertainty) -> dict:
    """{tau_liftoff, accel_liftoff} → {value, sd} (N·m, m/s²) at the parameter set ``params`` with the
    uncertainty ``unc``."""
    return first_order(torque_outcome, params, unc.at(params))


def stability_uncertainty(params, unc: Uncertainty, trunk_lean: float = 0.0) -> dict:
    """{rear_tip_deg, forward_tip_deg} → {value, sd} [°] at ``params`` with the uncertainty ``unc`` and
    the trunk at ``trunk_lean`` [rad]."""
    return first_order(lambda p: stability_outcome(p, trunk_lean), params, unc.at(params))


def liftoff_uncertainty(problem, params, result, unc: Uncertainty) -> dict:
    """{J, peak_torque, t_final} → {value, sd} (N²·s, N·m, s) of a converged lift-off ``result`` of
    ``problem`` (a LiftoffProblem) for ``params``, from the NLP's sensitivity to each parameter of ``unc``
    parameter (a bound active at the optimum stays active: an outcome held at it has sd 0)."""
    unc = unc.at(params)
    changes, moved = [], []
    for j, (name, value, sigma) in enumerate(zip(unc.names, unc.nominal, unc.sigma)):
        if sigma == 0.0:
            continue
        h = STEP_SHARE * sigma
        changes.append((compose(with_values(params, [name], [value + h])),
                        compose(with_values(params, [name], [value - h])), h))
        moved.append(j)
    out = {k: {"value": float(getattr(result, k)), "sd": 0.0} for k in ("J", "peak_torque", "t_final")}
    if not changes:
        return out
    derivatives = problem.sensitivity(result, compose(params), changes)
    for k, d in derivatives.items():
        grad = np.zeros(len(unc))
        grad[moved] = d
        out[k]["sd"] = standard_deviation(grad, unc)
    return out


def probability_at_most(mean: float, sd: float, limit: float) -> float:
    """P(y ≤ limit) for y ~ N(mean, sd²); sd = 0: 1 or 0."""
    if sd == 0.0:
        return float(mean <= limit)
    return 0.5 * math.erfc((mean - limit) / (sd * math.sqrt(2.0)))


def fitting_outcome(params) -> dict:
    """The closed-form quantities of a fitting row for ``params``: τ_nf [N·m], the rearward margin
    dx_cg [m] and the rearward tipping angle [°]."""
    body = compose(params)
    stability = stability_of(body, 2.0 * params.chair.wheel_mass, float(params.user.offset))
    return {"tau_liftoff": float(liftoff_torque_of(body).tau_liftoff), "margin": float(body.dx_cg),
            "rear_stability_deg": float(stability.rear_tip_deg)}


PROBABILITY_COLUMNS = ("tau_liftoff_sd", "margin_sd", "rear_stability_deg_sd", "p_torque_ok", "p_margin_ok",
                       "p_stability_ok")  # described in robustness.fitting.FITTING_COLUMNS


def fitting_probabilities(table, base, unc: Uncertainty):
    """A copy of the rows of the FittingTable ``table`` with the columns PROBABILITY_COLUMNS: each row's
    closed-form quantities' standard deviations and its verdicts as probabilities, for the chair
    ``base`` and the uncertainty ``unc`` (its σ, about each row's own user and offset). The lift-off
    OCP's feasibility is not made a probability (it is decided by τ_nf within the motor)."""
    frame = table.frame.copy()
    columns = {k: [] for k in PROBABILITY_COLUMNS}
    for row in frame.itertuples(index=False):
        params = base.replace(**{"user.stature": float(row.stature), "user.mass": float(row.mass),
                                 "user.offset": float(row.offset)})
        local = unc.at(params)
        nominal, grads = gradient(fitting_outcome, params, local)
        sd = {k: standard_deviation(grads[k], local) for k in nominal}
        columns["tau_liftoff_sd"].append(sd["tau_liftoff"])
        columns["margin_sd"].append(sd["margin"])
        columns["rear_stability_deg_sd"].append(sd["rear_stability_deg"])
        columns["p_torque_ok"].append(probability_at_most(nominal["tau_liftoff"], sd["tau_liftoff"], table.torque_max))
        columns["p_margin_ok"].append(probability_at_most(-nominal["margin"], sd["margin"], -table.margin))
        columns["p_stability_ok"].append(probability_at_most(
            -nominal["rear_stability_deg"], sd["rear_stability_deg"], -table.min_rear_stability))
    for name, values in columns.items():
        frame[name] = values
    return frame
