"""Certified counterparts of the simulated limits of seed 001's Tables 6.1–6.4.

Per table cell, beside the simulated limit:

* Table 6.4 (a parameter: user or chassis mass, l3, l4): the largest b such that one quadratic
  Lyapunov function certifies the linearised closed loop for every value in [nominal, b]; for
  condition 2 (initial tilt of 10°), more: the largest b such that, for every value in
  [nominal, b], one invariant ellipsoid under ±24 V contains the 10° tilt (where no ellipsoid
  reaches 10° — Freerun's free rolling, the sliding mode, Joystick's tighter loop — the local
  certificate, and why). b is searched inside the parameter's allowed range only.
* Tables 6.1–6.3, chassis tilt from rest (condition 1): the largest initial tilt inside an
  invariant ellipsoid under ±24 V of the nonlinear chair (``balance_regions.nonlinear_region``).
* Sampled laws (Ts): the Table 6.4 cells by a common discrete Lyapunov function of the sampled
  loop (``robustness.discrete_lyapunov``); their tilt cells are not covered.
* Everything else (a user's lean moves the equilibrium; the speed conditions are motions, not the
  upright rest) is not covered, and the row says why.

``certified_by`` holds a short code (CERTIFIED_BY is the legend): L… certificates are for the plant
linearised at upright, N… for the nonlinear chair without rolling resistance; the simulated limit
is the nonlinear chair's with rolling resistance, so the two can differ either way. A value that
reached its search's edge is censored (``certified_censored``: upper or lower), never a result.
"""

from __future__ import annotations

import math

import numpy as np

from wheeliekit.params.balance import BalanceParams
from wheeliekit.robustness.balance_regions import (REGION_CODES, nonlinear_region, region_code,
                                                    region_of_attraction)
from wheeliekit.robustness.certificates import LIMIT_TOL, certified_parameter_limit
from wheeliekit.robustness.lyapunov import certified_interval_end

TILT_CONDITION = np.deg2rad(10.0)  # rad, Table 6.4 condition 2 (§6.1)
CERTIFIED_BY = {  # code → meaning: the legend of the certified_by column
    "LP": "linearised chair, unsaturated: one common Lyapunov P for every value in [nominal, value]",
    "LP~": "LP for the sliding mode: its stiff loop (|λ| up to ≈ 3400 1/s) is at the edge of the solver's "
           "accuracy; some of its limits (Indoor l3, l4) move by up to 18 % when its matrices are perturbed "
           "by 1e-13 — valid (re-checked) lower bounds, not reproducible to the bisection's tolerance",
    "LE": "linearised chair under ±24 V: one invariant ellipsoid holding the 10° tilt for every value "
          "in [nominal, value]",
    "NE": "nonlinear chair without rolling resistance under ±24 V: the largest initial tilt inside an "
          "invariant ellipsoid (convex hull of its Jacobians over a box of tilt, tilt rate and speed)",
    "LD": "linearised sampled-data loop (zero-order hold over Ts), unsaturated: one common discrete "
          "Lyapunov P (AᵀPA − P ≺ 0) for every value in [nominal, value]",
    "not LE": "no LE (the cell is LP or LD), for the reason that follows",
    "none": "no certificate, for the reason that follows",
    "<10° (x°)": "the nominal chair's largest ellipsoid under ±24 V holds x° < 10°",
    "FR": "Freerun: a line of equilibria (free rolling, v not controlled), no bounded invariant ellipsoid "
          "(LP certifies convergence to that line)",
    "SM": "the sliding mode's boundary layer is a second nonlinearity (slope 2400 V per unit σ); its "
          "sector LMIs failed the NumPy check, so none is reported",
    "sampled": "a sampled law: no invariant ellipsoid (region of attraction) is computed for sampled laws",
    "lean": "a user's lean moves the equilibrium: not covered",
    "motion": "a speed condition is a motion; the certificates are about upright rest",
    "failed": "no answer of the solver passed the NumPy check",
}


def allowed_range(name: str) -> tuple[float, float]:
    """The range BalanceParams allows for the parameter ``name`` (its validation bounds, a strict one
    taken as the end): (low, high) in its unit, ±inf where unbounded."""
    low, high = -math.inf, math.inf
    for bound in BalanceParams.model_fields[name].metadata:
        low = getattr(bound, "ge", getattr(bound, "gt", low))
        high = getattr(bound, "le", getattr(bound, "lt", high))
    return float(low), float(high)


def certified_search(params: BalanceParams, name: str, bracket: tuple[float, float]) -> tuple[float, float]:
    """Where a Table 6.4 certificate is searched: [nominal, the simulated bracket's top], cut to
    the parameter's allowed range; nominal is the value of ``name`` in ``params``, ``bracket`` the
    simulated (low, high). Returns (start, end) in the parameter's unit."""
    return float(getattr(params, name)), min(float(bracket[1]), allowed_range(name)[1])


def _searched(value: float, end: float) -> tuple[float, str]:
    """(value, censoring) of an interval search: the whole range certified → (end, "upper"); not even
    its first step → (NaN, "lower"), for which the caller reports the search's start."""
    if math.isnan(value):
        return value, "lower"
    return value, "upper" if value >= end else ""


def _cell(value, by, censored="") -> dict:
    return {"certified": float(value), "certified_by": by, "certified_censored": censored}


def _local(controller, params, name, start, end, tol, memo) -> dict:
    """LP over [nominal, b] (memoised: conditions 1 and 3, and 2's fallback, share it)."""
    key = ("local", name, end)
    if key not in memo:
        value, censored = _searched(certified_parameter_limit(controller, params, name, end, tol), end)
        memo[key] = _cell(start if censored == "lower" else value, "LP~" if hasattr(controller, "S") else "LP",
                          censored)
    return memo[key]


def _sampled(table, controller, params, quantity, condition, searched, bracket, memo) -> dict:
    """A sampled law's cell: LD over [nominal, b] for Table 6.4, nothing else covered."""
    from wheeliekit.robustness.discrete_lyapunov import certified_parameter_limit_discrete
    if table != "6.4":
        return _cell(math.nan, "none: " + ("sampled" if quantity == "chassis_longitudinal_lean" else "lean"))
    start, end = certified_search(params, searched, bracket)
    key = ("sampled", searched, end)
    if key not in memo:
        found = certified_parameter_limit_discrete(controller, params, searched, end, LIMIT_TOL * abs(start))
        value, censored = _searched(found, end)
        memo[key] = _cell(start if censored == "lower" else value, "LD", censored)
    return memo[key] if condition != "2" else {**memo[key], "certified_by": "LD, not LE: sampled"}


def _region_limit(controller, params, name, start, end, tol) -> tuple[dict | None, str]:
    """LE over [nominal, b], or None and why not. The nominal chair is asked first: a box holding it
    cannot be certified where it alone is not."""
    def holds(box=None):
        return region_of_attraction(controller, params, box, points=3, at_least=TILT_CONDITION)
    nominal = holds()
    if nominal.certified:
        value, censored = _searched(certified_interval_end(holds, name, start, end, tol), end)
        if censored != "lower":
            return _cell(value, "LE", censored), ""
    if not nominal.certified and nominal.status in REGION_CODES:  # refused before any solve
        return None, region_code(nominal.status)
    reach = region_of_attraction(controller, params)
    if not reach.certified:
        return None, region_code(reach.status)
    return None, f"<10° ({np.rad2deg(reach.reach):.1f}°)"


def _tilt(controller, params: BalanceParams) -> dict:
    """NE: the nonlinear chair's certified tilt (censored where its state box's tilt stopped it)."""
    cert = nonlinear_region(controller, params)
    if not cert.certified:
        return _cell(math.nan, f"none: {region_code(cert.status)}")
    return _cell(cert.reach, "NE", cert.censored)


def certified_cell(table: str, controller, params: BalanceParams, quantity: str, condition: str,
                   searched: str, bracket: tuple[float, float], memo: dict | None = None) -> dict:
    """{certified (the cell's unit), certified_by (a CERTIFIED_BY code), certified_censored}; ``memo``
    shares work between the cells of one controller × mode.

    ``table``: "6.4" or one of "6.1"–"6.3"; ``controller`` on the chair ``params``; ``quantity`` and
    ``condition``: the cell (balance_limits.limit_cases); ``searched``: the BalanceParams field or
    initial value the simulation searches; ``bracket``: its simulated (low, high), in its unit."""
    memo = {} if memo is None else memo
    if getattr(controller, "Ts", None) is not None:  # sampled laws: robustness.discrete_lyapunov
        return _sampled(table, controller, params, quantity, condition, searched, bracket, memo)
    if table == "6.4":
        start, end = certified_search(params, searched, bracket)
        tol = LIMIT_TOL * abs(start)  # relative to the nominal value
        if condition != "2":
            return _local(controller, params, searched, start, end, tol, memo)
        region, why = _region_limit(controller, params, searched, start, end, tol)
        if region is not None:
            return region
        local = _local(controller, params, searched, start, end, tol, memo)
        return {**local, "certified_by": f"{local['certified_by']}, not LE: {why}"}
    if quantity == "chassis_longitudinal_lean":
        if condition != "1":
            return _cell(math.nan, "none: motion")
        return _tilt(controller, params)
    return _cell(math.nan, "none: lean")
