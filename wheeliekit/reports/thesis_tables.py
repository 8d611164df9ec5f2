"""What a reader of a thesis-style table (Tables 6.1–6.4) needs beside it: each row's unit and a
legend of the operating modes and of the test conditions the columns are named after."""

from __future__ import annotations

import numpy as np
import pandas as pd

QUANTITY_UNITS = {"user_longitudinal_lean": "rad", "user_lateral_lean": "rad",
                  "chassis_longitudinal_lean": "rad", "user_mass": "kg", "chassis_mass": "kg",
                  "l3": "m", "l4": "m"}
QUANTITY_MEANING = {
    "user_longitudinal_lean": "the user's forward lean θ4 the chair survives",
    "user_lateral_lean": "the user's sideways lean α4 ('-' in the thesis: no influence)",
    "chassis_longitudinal_lean": "the chassis's initial tilt θ3 the loop recovers from",
    "user_mass": "user mass m4", "chassis_mass": "chassis mass m3",
    "l3": "chassis centre-of-mass height l3", "l4": "user centre-of-mass height l4",
}
MODES = {
    "freerun": "output ω and the tilt θ3 (eq 5.1): the speed v is not controlled, the chair rolls freely",
    "indoor": "output ω (eq 5.2): the turning rate is held, the speed follows the user",
    "joystick": "outputs v and ω (eq 5.3): the joystick sets speed and turning rate",
}


def with_units(summary: pd.DataFrame) -> pd.DataFrame:
    """The layout with a unit column after ``quantity`` (rad, kg or m per row).

    ``summary``: a limits table; the unit is "-" for a quantity not in QUANTITY_UNITS,
    and a table without a ``quantity`` column, or with a ``unit`` column already, is
    returned unchanged."""
    if "quantity" not in summary or "unit" in summary:
        return summary
    out = summary.copy()
    out.insert(list(out.columns).index("quantity") + 1, "unit", out["quantity"].map(QUANTITY_UNITS).fillna("-"))
    return out


def conditions(table: str) -> pd.DataFrame:
    """The §6.1 test conditions of ``table`` (the number after the mode in a column's name)."""
    from wheeliekit.robustness.balance_limits import ROBUSTNESS_CONDITIONS, SPEED_CONDITIONS

    if table == "6.4":
        text = {"theta4": lambda v: f"user leaned forward {np.degrees(v):.0f}°",
                "theta3_0": lambda v: f"chassis released from a {np.degrees(v):.0f}° tilt",
                "v_ref": lambda v: f"speed reference {v:g} m/s"}
        rows = [{"condition": k, "what is set": "; ".join(text.get(n, lambda v, n=n: f"{n} = {v:g}")(v)
                                                          for n, v in fixed.items()) + ", the rest nominal"}
                for k, fixed in ROBUSTNESS_CONDITIONS.items()]
    else:
        rows = [{"condition": k, "what is set": f"speed v = {v:g} m/s, turning rate ω = {w:g} rad/s"
                 + (" (at rest)" if v == 0 and w == 0 else "")} for k, (v, w) in SPEED_CONDITIONS.items()]
    return pd.DataFrame(rows)


def legend(table: str) -> list[tuple[str, pd.DataFrame]]:
    """(heading, frame) tables: the columns' modes and conditions, and the rows' quantities.

    ``table``: the thesis table's number (``"6.1"`` … ``"6.4"``), whose conditions are
    listed."""
    return [
        ("Legend: columns 'mode-condition' — the modes", pd.DataFrame({"mode": list(MODES), "what is controlled": list(MODES.values())})),
        (f"Legend: the conditions of Table {table} (thesis §6.1)", conditions(table)),
        ("Legend: the rows", pd.DataFrame({"quantity": list(QUANTITY_UNITS), "unit": list(QUANTITY_UNITS.values()),
                                           "meaning": [QUANTITY_MEANING[q] for q in QUANTITY_UNITS]})),
    ]


def thesis_order(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows in the thesis's order: controller (PI, LQR, SMC, then ours), quantity as printed, mode
    (Freerun, Indoor, Joystick), condition — not the order the study's points happened to finish.

    ``frame``: the rows, sorted by whichever of ``controller``, ``quantity``, ``mode``
    and ``condition`` it has (unchanged with none of them); an unknown controller,
    quantity or mode sorts last, conditions sort as text."""
    from wheeliekit.robustness.balance_limits import CONTROLLER_ORDER

    ranks = {"controller": list(CONTROLLER_ORDER), "quantity": list(QUANTITY_UNITS), "mode": list(MODES)}
    keys = [c for c in ("controller", "quantity", "mode", "condition") if c in frame]
    if not keys:
        return frame

    def rank(col):
        order = ranks.get(col.name)
        if order is None:
            return col.astype(str)
        return col.map(lambda v: order.index(v) if v in order else len(order))
    return frame.sort_values(keys, key=rank, kind="stable").reset_index(drop=True)


def printed_bounds(summary: pd.DataFrame, table: str) -> pd.DataFrame:
    """The layout with a printed bound as the thesis prints it ('+2000': more than 2000), not as a
    plain number (reference: TABLE_6_4_ROBUSTNESS["kind"]).

    ``summary``: the limits table (columns ``controller``, ``quantity`` and
    ``<cell> printed``); ``table``: its number; only Table ``"6.4"`` has bounds, any
    other is returned unchanged."""
    if table != "6.4" or "controller" not in summary or "quantity" not in summary:
        return summary
    from wheeliekit import reference_seed001 as printed

    names = {"PI": "pi", "LQR": "lqr", "MD": "smc"}
    out = summary.copy()
    for controller, quantities in printed.TABLE_6_4_ROBUSTNESS.get("kind", {}).items():
        for quantity, cells in quantities.items():
            for cell, kind in cells.items():
                column = f"{cell.lower()} printed"
                rows = (out["controller"] == names.get(controller)) & (out["quantity"] == quantity)
                if column in out and rows.any() and kind == "lower-bound":
                    out[column] = out[column].astype(object)
                    out.loc[rows, column] = [f"+{float(v):g} (more than {float(v):g})" for v in out.loc[rows, column]]
    return out
