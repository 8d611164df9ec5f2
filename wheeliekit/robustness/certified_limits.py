"""Certified counterparts of the simulated limits of seed 001's Tables 6.1–6.4.

Per table cell, beside the simulated limit:

* Table 6.4 (a parameter: user or chassis mass, l3, l4): the largest b such that one quadratic
  Lyapunov function certifies the linearised closed loop for every value in [nominal, b]; for
  condition 2 (initial tilt of 10°), more: the largest b such that, for every value in
  [nominal, b], one invariant ellipsoid under ±24 V contains the 10° tilt (where no ellipsoid
  reaches 10° — Freerun's free rolling, the sliding mode, Joystick's tighter loop — the local
  certificate, and why).
* Tables 6.1–6.3, chassis tilt from rest (condition 1): the largest initial tilt inside an
  invariant ellipsoid under ±24 V of the nonlinear chair (``balance_regions.nonlinear_region``).
* Sampled laws (Ts): the Table 6.4 cells by a common discrete Lyapunov function of the sampled
  loop (``robustness.discrete_lyapunov``); their tilt cells are not covered.
* Everything else (a user's lean moves the equilibrium; the speed conditions are motions, not the
  upright rest) is not covered, and the row says why.

Except the nonlinear region, every certificate is for the plant linearised at upright — the
simulated limit is the nonlinear chair's — so the two can differ either way; the README says where.
"""

from __future__ import annotations

import math

import numpy as np

from wheeliekit.params.balance import BalanceParams
from wheeliekit.robustness.balance_regions import nonlinear_region, region_of_attraction
from wheeliekit.robustness.certificates import LIMIT_TOL, certified_parameter_limit
from wheeliekit.robustness.lyapunov import certified_interval_end

TILT_CONDITION = np.deg2rad(10.0)  # rad, Table 6.4 condition 2 (§6.1)
LOCAL = "common P over [nominal, value] (linearised, unsaturated)"
REGION = "invariant ellipsoid under ±24 V, nonlinear chair without rolling resistance (Jacobian LDI)"
REGION_TILT = "ellipsoid under ±24 V holding the 10° tilt for every value in [nominal, value] (linearised)"


def _why_not(status: str) -> str:
    return status if status.startswith("not covered") else f"not certified: {status}"


def _region_limit(controller, params: BalanceParams, name: str, end: float, tol: float) -> tuple[float, str]:
    """Largest b with the 10° tilt inside one invariant ellipsoid for every value in [nominal, b]."""
    start = float(getattr(params, name))
    value = certified_interval_end(
        lambda box: region_of_attraction(controller, params, box, points=3, at_least=TILT_CONDITION),
        name, start, end, tol)
    if not math.isnan(value):
        return value, REGION_TILT
    nominal = region_of_attraction(controller, params)
    if not nominal.certified:
        return math.nan, _why_not(nominal.status)
    return math.nan, f"not certified: the nominal ellipsoid reaches {np.rad2deg(nominal.reach):.1f}° < 10°"


def certified_cell(table: str, controller, params: BalanceParams, quantity: str, condition: str,
                   searched: str, bracket: tuple[float, float]) -> tuple[float, str]:
    """(certified value in the cell's unit, how it was certified — or why it was not)."""
    if getattr(controller, "Ts", None) is not None:  # sampled laws: robustness.discrete_lyapunov
        from wheeliekit.robustness.discrete_lyapunov import sampled_cell
        return sampled_cell(table, controller, params, quantity, condition, searched, bracket,
                            LIMIT_TOL * abs(float(getattr(params, searched, 1.0))))
    if table == "6.4":
        end = bracket[1]
        tol = LIMIT_TOL * abs(float(getattr(params, searched)))  # relative to the nominal value
        if condition == "2":
            value, how = _region_limit(controller, params, searched, end, tol)
            if not math.isnan(value):
                return value, how
            local = certified_parameter_limit(controller, params, searched, end, tol)
            return local, f"{LOCAL}; no 10° ellipsoid: {how}"
        return certified_parameter_limit(controller, params, searched, end, tol), LOCAL
    if quantity == "chassis_longitudinal_lean":
        if condition != "1":
            return math.nan, "not covered: a speed condition is a motion, the certificate is about upright rest"
        cert = nonlinear_region(controller, params)
        return (cert.reach, REGION) if cert.certified else (math.nan, _why_not(cert.status))
    return math.nan, "not covered: a user's lean moves the equilibrium"
