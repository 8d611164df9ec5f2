"""Operating limits (seed 001 Tables 6.1–6.3) and parametric robustness (Table 6.4) by bisection
on the batch simulator, with an explicit, configurable stability criterion.

Every bisection of a controller × mode runs in lock-step: each iteration simulates all of its
conditions × quantities together in one batch.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from wheeliekit.models.balance import BALANCE_PARAM_NAMES, W_NAMES, to_vector
from wheeliekit.params.balance import BalanceParams
from wheeliekit.robustness.certified_limits import certified_cell
from wheeliekit.robustness.limits import censored_text
from wheeliekit.sim.batch import BatchOptions, BatchResult, simulate_batch

CONTROLLER_ORDER = ("pi", "lqr", "smc", "dsmc", "robust", "scheduled")
SPEED_CONDITIONS = {"1": (0.0, 0.0), "2": (0.5, 0.0), "3": (0.0, 0.3), "4": (0.5, 0.3)}  # §6.1
OPERATING = {  # Tables 6.1–6.3: quantity → (what is set, bracket [rad])
    "user_longitudinal_lean": ("theta4", (0.0, 1.2)),
    "user_lateral_lean": ("alpha4", (0.0, 1.5)),
    "chassis_longitudinal_lean": ("theta3_0", (0.0, 0.49)),
}
ROBUSTNESS = {  # Table 6.4: quantity → (parameter, bracket)
    "user_mass": ("m4", (80.0, 2500.0)), "chassis_mass": ("m3", (45.0, 2500.0)),
    "l3": ("l3", (0.2, 3.0)), "l4": ("l4", (0.35, 3.0)),
}
ROBUSTNESS_CONDITIONS = {  # Table 6.4 conditions (§6.1): lean 15°, initial tilt 10°, v_ref 0.5 m/s
    "1": {"theta4": np.deg2rad(15.0)}, "2": {"theta3_0": np.deg2rad(10.0)}, "3": {"v_ref": 0.5}}
ROBUSTNESS_MODES = {"freerun": ("2",), "indoor": ("1", "2"), "joystick": ("1", "2", "3")}
LIMIT_COLUMNS = {"controller": ("-", "pi, lqr, smc, dsmc (discrete sliding mode), robust, scheduled"), "mode": ("-", "operating mode"),
                 "condition": ("-", "test condition of §6.1"), "quantity": ("-", "what is searched"),
                 "limit": ("rad, kg or m", "largest stable value"), "printed": ("rad, kg or m", "thesis"),
                 "diff": ("rad, kg or m", "ours − printed"), "reason_above": ("-", "why the next value fails"),
                 "certified": ("rad, kg or m", "certified counterpart of limit (robustness.certified_limits)"),
                 "certified_by": ("-", "which certificate (L…: linearised chair, N…: nonlinear chair without "
                                  "rolling resistance), or why none: a code of certified_limits.CERTIFIED_BY"),
                 "limit_censored": ("-", "upper: stable at the search's top (the limit is at least that); "
                                    "lower: unstable at its bottom; empty: a result"),
                 "certified_censored": ("-", "upper: certified over the whole search range; lower: not even "
                                        "its first step; empty: a result")}
AT_TOP, AT_BOTTOM = "stable at the bracket's top", "unstable at the bracket's bottom"  # censored


@dataclass(frozen=True)
class BalanceCriterion:
    """Stable: no fall, finite, settled at the end (|θ̇3| small; θ3 itself may settle off zero
    when the user leans — §5.1's Indoor does exactly that), not locked in saturation."""

    final_theta3: float | None = None
    """Bound on |θ3| at the end [rad]; None: any settled angle (a leaning user)."""
    final_rate: float = 0.05
    """Bound on |θ̇3| at the end [rad/s]."""
    saturation_lock: float = 0.9
    """Share of the last second saturated that counts as locked [-]."""
    t_final: float = 10.0
    """Duration of each run [s]."""
    fall: float | None = None
    """|θ3| past this is a fall [rad]; None: the batch simulator's own (BatchOptions.theta3_limit,
    0.5 rad)."""
    u_max: float | None = None
    """The motors' voltage saturation for the runs, |u| ≤ u_max [V]; None: the controller's own
    (24 V, the supply)."""
    peak_voltage: float | None = None
    """A run whose largest |u| reaches this counts as unstable ("saturation") [V]; None: the motors
    may saturate (only a saturation lock fails)."""

    def judge(self, res: BatchResult) -> tuple[np.ndarray, np.ndarray]:
        """(stable, reason) per point of the batch run ``res``; the reason is the first that applies
        of divergence, fall, saturation lock, saturation (with ``peak_voltage``) and no convergence,
        else ok."""
        reason = np.full(res.fell.shape, "ok", dtype=object)
        settled = np.abs(res.final[2]) < self.final_rate
        if self.final_theta3 is not None:
            settled &= np.abs(res.final[3]) < self.final_theta3
        reason[~settled] = "no convergence"
        if self.peak_voltage is not None:
            reason[res.max_abs_voltage >= self.peak_voltage - 1e-9] = "saturation"
        reason[res.saturated_fraction_end >= self.saturation_lock] = "saturation lock"
        reason[res.fell] = "fall"
        reason[~res.finite] = "divergence"
        return reason == "ok", reason


def batch_inputs(params: BalanceParams, mode: str, cases: list[dict]):
    """Batch inputs for ``cases`` {param: value, theta4, alpha4, theta3_0, v0, w0, v_ref, w_ref}: any
    BalanceParams field overrides the chair ``params``; the user's leans theta4, alpha4 [rad], the
    initial tilt theta3_0 [rad], speed v0 [m/s] and yaw rate w0 [rad/s], the references v_ref [m/s]
    and w_ref [rad/s] (0 when absent) as ``mode`` ("freerun", "indoor", "joystick") takes them.
    Returns (params, x0, w, r) as ``sim.batch.simulate_batch`` takes them, one column per case."""
    n = len(cases)
    base = np.array(to_vector(params), float)
    P = np.tile(base[:, None], (1, n))
    X0, W = np.zeros((4, n)), np.zeros((len(W_NAMES), n))
    W[W_NAMES.index("h_C")] = 0.35
    R = []
    for k, c in enumerate(cases):
        for name, value in c.items():
            if name in BALANCE_PARAM_NAMES:
                P[BALANCE_PARAM_NAMES.index(name), k] = value
        W[W_NAMES.index("theta4"), k] = c.get("theta4", 0.0)
        W[W_NAMES.index("alpha4"), k] = c.get("alpha4", 0.0)
        X0[:, k] = (c.get("v0", 0.0), c.get("w0", 0.0), 0.0, c.get("theta3_0", 0.0))
        refs = {"joystick": (c.get("v_ref", 0.0), c.get("w_ref", 0.0)), "indoor": (c.get("w_ref", 0.0),),
                "freerun": (c.get("w_ref", 0.0), 0.0)}[mode]
        R.append(refs)
    return P, X0, W, np.array(R, float).T


def bisect_batch(controller, params: BalanceParams, mode: str, fixed: list[dict], searched: list[str],
                 brackets: list[tuple[float, float]], tol: float, criterion: BalanceCriterion,
                 options: BatchOptions | None = None, noise_sigma=None, seed: int = 0):
    """Largest stable value of ``searched[k]`` in ``brackets[k]`` for each case, all in lock-step.

    ``controller`` in ``mode`` on the chair ``params``; case k sets ``fixed[k]`` and the searched value
    (keys of ``batch_inputs``; the values in their units); ``tol``: the bisection's tolerance, shared
    by every case (the searched values' unit); ``criterion``: what is stable (its t_final [s] the
    runs' length, its fall [rad] and u_max [V], when given, the simulator's and the law's); ``options``: the batch simulator's; ``noise_sigma``, ``seed``: a discrete law's
    sensor noise (per state) and its seed. Returns (limit, reason) per case: the limit (the
    bracket's top if stable there, NaN if unstable at its bottom) and why the next value fails
    (AT_TOP, AT_BOTTOM or the criterion's reason)."""
    lo = np.array([b[0] for b in brackets], float)
    hi = np.array([b[1] for b in brackets], float)
    if criterion.fall is not None:
        options = replace(options or BatchOptions(), theta3_limit=criterion.fall)
    if criterion.u_max is not None:
        controller = replace(controller, u_max=criterion.u_max)

    def stable_at(values):
        cases = [{**fixed[k], searched[k]: values[k]} for k in range(len(values))]
        res = simulate_batch(controller, *batch_inputs(params, mode, cases), criterion.t_final, options,
                             noise_sigma, seed)
        return criterion.judge(res)

    ok_lo, _ = stable_at(lo)
    ok_hi, why_hi = stable_at(hi)
    reason = np.where(ok_hi, AT_TOP, why_hi).astype(object)
    a, b = lo.copy(), hi.copy()
    active = ok_lo & ~ok_hi
    while np.any(active & (b - a > tol)):
        mid = 0.5 * (a + b)
        ok, why = stable_at(np.where(active, mid, a))
        step = active & (b - a > tol)
        a = np.where(step & ok, mid, a)
        b = np.where(step & ~ok, mid, b)
        reason = np.where(step & ~ok, why, reason)
    limit = np.where(ok_hi, hi, np.where(ok_lo, a, np.nan))
    reason = np.where(~ok_lo, AT_BOTTOM, reason)
    return limit, reason


def _printed(table: str, controller: str, mode: str, quantity: str, condition: str):
    from wheeliekit import reference_seed001 as printed
    key = {"pi": "PI", "lqr": "LQR", "smc": "MD"}.get(controller)
    if key is None:  # dsmc, robust and scheduled controllers: not in the thesis
        return None
    if table == "6.4":
        col = f"{mode.title()}-{condition}"
        return printed.TABLE_6_4_ROBUSTNESS["value"][key][quantity].get(col)
    entry = {"freerun": printed.TABLE_6_1_FREERUN_LIMITS, "indoor": printed.TABLE_6_2_INDOOR_LIMITS,
             "joystick": printed.TABLE_6_3_JOYSTICK_LIMITS}[mode]["value"][key]
    return entry.get(quantity, {}).get(condition)


def limit_cases(table: str, mode: str) -> list[dict]:
    """The (condition, quantity) cells of a table for a mode, with what is fixed and searched."""
    cases = []
    if table == "6.4":
        for cond in ROBUSTNESS_MODES[mode]:
            for quantity, (name, bracket) in ROBUSTNESS.items():
                cases.append({"condition": cond, "quantity": quantity, "fixed": dict(ROBUSTNESS_CONDITIONS[cond]),
                              "searched": name, "bracket": bracket, "tol": 0.01})
        return cases
    for cond, (v, w) in SPEED_CONDITIONS.items():
        for quantity, (name, bracket) in OPERATING.items():
            if mode == "freerun" and quantity == "user_longitudinal_lean":
                continue  # not evaluated in Freerun (§6.1: v is not controlled)
            cases.append({"condition": cond, "quantity": quantity,
                          "fixed": {"v0": v, "w0": w, "v_ref": v, "w_ref": w},
                          "searched": name, "bracket": bracket, "tol": 0.002})
    return cases


def limit_rows(table: str, controller, mode: str, params: BalanceParams, cells=None,
               criterion: BalanceCriterion | None = None, noise_sigma=None, seed: int = 0,
               options: BatchOptions | None = None, certify: bool = True) -> list[dict]:
    """Rows (simulated limit beside the printed value and, with ``certify``, the certified one) of
    one controller × mode of Table 6.1–6.3 or 6.4; ``cells`` restricts to some (condition, quantity).

    ``table``: "6.4" (parametric robustness) or "6.1"–"6.3" (operating limits; ``mode``, one of
    freerun, indoor, joystick, decides which); ``controller``: the law on the chair ``params``;
    ``criterion``: what is stable (default BalanceCriterion()); ``noise_sigma``, ``seed``: a discrete
    law's sensor noise (per state) and its seed; ``options``: the batch simulator's. Returns one
    dict per cell, the columns of LIMIT_COLUMNS (limits in rad, kg or m)."""
    criterion = criterion or BalanceCriterion()
    cases = [c for c in limit_cases(table, mode) if cells is None or (c["condition"], c["quantity"]) in cells]
    if not cases:
        return []
    tol = min(c["tol"] for c in cases)
    limit, reason = bisect_batch(controller, params, mode, [c["fixed"] for c in cases],
                                 [c["searched"] for c in cases], [c["bracket"] for c in cases], tol,
                                 criterion, options, noise_sigma, seed)
    name = controller.to_dict()["kind"]
    rows, memo = [], {}
    for c, lim, why in zip(cases, limit, reason):
        printed = _printed(table, name, mode, c["quantity"], c["condition"])
        censored = {AT_TOP: "upper", AT_BOTTOM: "lower"}.get(str(why), "")
        value = c["bracket"][0] if censored == "lower" else float(lim)
        row = {"controller": name, "mode": mode, "condition": c["condition"], "quantity": c["quantity"],
               "limit": value, "limit_censored": censored, "printed": printed,
               "diff": (value - printed) if printed is not None and not censored else np.nan,
               "reason_above": str(why)}
        if certify:  # cells of one controller × mode share their work (memo)
            row.update(certified_cell(table, controller, params, c["quantity"], c["condition"],
                                      c["searched"], c["bracket"], memo))
        rows.append(row)
    return rows


def search_ranges(table: str, params: BalanceParams) -> pd.DataFrame:
    """Per quantity: the simulated search (bracket, tolerance), the certified one and the range the
    parameter is allowed (BalanceParams); for Tables 6.1–6.3 the certified tilt's range is the
    largest tilt box of the nonlinear region's Jacobians, and the chair falls at 0.5 rad.

    ``table``: "6.4" or one of "6.1"–"6.3" (every mode's quantities); ``params``: the chair whose
    values start Table 6.4's certified searches. Returns one row per quantity (rad, kg or m)."""
    from wheeliekit.robustness.balance_regions import FALL, LDI_BOXES
    from wheeliekit.robustness.certificates import LIMIT_TOL
    from wheeliekit.robustness.certified_limits import allowed_range, certified_search
    rows = []
    for c in {c["quantity"]: c for mode in ROBUSTNESS_MODES for c in limit_cases(table, mode)}.values():
        row = {"quantity": c["quantity"], "searched": c["searched"], "simulated_from": c["bracket"][0],
               "simulated_to": c["bracket"][1], "simulated_tol": c["tol"], "certified_from": np.nan,
               "certified_to": np.nan, "certified_tol": np.nan, "allowed_from": np.nan, "allowed_to": np.nan}
        if table == "6.4":
            start, end = certified_search(params, c["searched"], c["bracket"])
            row.update(certified_from=start, certified_to=end, certified_tol=LIMIT_TOL * abs(start),
                       allowed_from=allowed_range(c["searched"])[0], allowed_to=allowed_range(c["searched"])[1])
        elif c["quantity"] == "chassis_longitudinal_lean":
            row.update(certified_from=0.0, certified_to=max(b[0] for b in LDI_BOXES), allowed_from=0.0,
                       allowed_to=FALL)
        rows.append(row)
    return pd.DataFrame(rows)


SEARCH_RANGE_NOTE = (
    "The certified search stays inside the parameter's allowed range. The simulated search of Table "
    "6.4 goes beyond it (masses to 2500 kg, lengths to 3 m) because the thesis prints limits up to "
    "+2000 kg (sliding mode, chassis mass) and 2.21 m (l3), which only such a search can compare with; "
    "those are studies of the model, not chairs. A value at a search's edge is shown as a bound: "
    "≥ top (stable, or certified, over the whole search) or ≤ bottom (unstable at the bottom, or not "
    "even its first step certified).")


def shown(frame: pd.DataFrame) -> pd.DataFrame:
    """The frame with every censored limit / certified value as its bound's text (for pages)."""
    out = frame.copy()
    for value in ("limit", "certified"):
        flag = f"{value}_censored"
        if value in out and flag in out:
            out[value] = [censored_text(v, c) for v, c in zip(out[value], out[flag].fillna(""))]
    return out


LAYOUT_VALUES = ("limit", "certified", "printed", "diff")


def thesis_layout(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows controller × quantity, columns mode-condition (ours, certified, printed, diff), like the
    thesis; controllers in the order pi, lqr, smc, dsmc, robust, scheduled. A censored value is its
    bound's text ("≥ 3.0 (search bound)"), never a plain number. ``frame``: rows of ``limit_rows``
    (LIMIT_COLUMNS) of any controllers and modes."""
    values = [v for v in LAYOUT_VALUES if v in frame]
    frame = shown(frame).assign(column=frame["mode"] + "-" + frame["condition"])
    for v in values:
        frame[v] = [x if isinstance(x, str) else pd.to_numeric(x, errors="coerce") for x in frame[v]]
    wide = frame.set_index(["controller", "quantity", "column"])[values].unstack("column")
    wide.columns = [f"{col} {what}" for what, col in wide.columns]
    order = sorted(wide.columns, key=lambda c: (c.split(" ")[0], values.index(c.split(" ")[1])))
    wide = wide[order].reset_index()
    for c in order:  # all-number columns stay numbers
        if not any(isinstance(x, str) for x in wide[c]):
            wide[c] = pd.to_numeric(wide[c], errors="coerce")
    rank = wide["controller"].map({k: i for i, k in enumerate(CONTROLLER_ORDER)})
    return (wide.assign(_rank=rank).sort_values(["_rank", "quantity"], kind="mergesort")
            .drop(columns="_rank").reset_index(drop=True))
