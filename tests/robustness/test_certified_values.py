"""Certified values against recorded reference values.

data/certified_before.csv holds reference values (recorded with cvxpy problems rebuilt at every
solve; the package now solves cached cvxpy problems with DPP parameters): Table 6.4 and 6.2/6.3 cells of `wheeliekit reproduce` and rows of
the certificates overview. Each is recomputed here and must agree within its search's tolerance
(``tol``: the bisection step of that search). Table 6.4 cells above the parameter's allowed range
were found with the old search end (2500 kg, 3 m); they are recomputed with that end, and the
table itself now reports them censored at the allowed maximum. The two robust Joystick rows are
recorded from the synthesis solved to optimality (K = −154.1, 70.5, −91.35, −362.0; trace 56,508 at
every conditioning scale from 30 to 1000); the values first recorded came from an inaccurate solve.

Left out, on purpose: the sliding mode's certified masses. They are not reproducible even with the
old code — perturbing its closed loops by 1e-13 (relative) moves Joystick's chassis mass between
236 and 444 kg — so no tolerance would make a test of them meaningful (README).
"""

from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.robustness.balance_limits import ROBUSTNESS
from wheeliekit.robustness.certificates import certified_parameter_limit
from wheeliekit.robustness.certified_limits import allowed_range, certified_cell

BEFORE = pd.read_csv(Path(__file__).parent / "data" / "certified_before.csv", keep_default_na=False,
                     na_values=[""])
BASE = plant_params("derived-fit")


@lru_cache(maxsize=None)
def law(name, mode):
    return design_balance(name, mode, "derived-fit")


@lru_cache(maxsize=None)
def overview_row(controller, mode):
    from wheeliekit.robustness.certification import certify_balance, certify_wheelie
    run = certify_wheelie(controller, points=3) if not mode else certify_balance(controller, mode, "derived-fit", points=3)
    assert run.certificate.verify() and all(r.verify() for r in run._regions() if r.certified)  # NumPy
    return run.summary()


def ours(row) -> tuple[float, str]:
    """(value, how) recomputed for one recorded row."""
    if row.kind in ("LP", "LE", "NE"):
        table = "6.4" if row.kind != "NE" else ("6.2" if row["mode"] == "indoor" else "6.3")
        condition = row["where"].rsplit("-", 1)[1]
        bracket = ROBUSTNESS[row.quantity][1] if table == "6.4" else (0.0, 0.49)
        cell = certified_cell(table, law(row.controller, row["mode"]), BASE, row.quantity, condition,
                              row.parameter, bracket)
        assert cell["certified_by"].startswith(row.kind), cell
        if row.kind == "NE" or row.before < allowed_range(row.parameter)[1]:
            return cell["certified"], "the table's own search"
        # beyond the allowed range: the table says "≥ top (search bound)"; the old search end finds it
        assert cell["certified_censored"] == "upper" and cell["certified"] == allowed_range(row.parameter)[1]
        return (certified_parameter_limit(law(row.controller, row["mode"]), BASE, row.parameter, row.search_end,
                                          row.tol), f"searched to {row.search_end:g} as before")
    mode = row["mode"] if isinstance(row["mode"], str) else None  # the wheelie has none
    return overview_row(row.controller, mode)[row.kind], "certificates overview"


@pytest.mark.parametrize("index", range(len(BEFORE)), ids=lambda i: "-".join(
    str(v) for v in BEFORE.loc[i, ["kind", "controller", "mode", "quantity"]] if isinstance(v, str)))
def test_certified_value_unchanged(index):
    row = BEFORE.loc[index]
    value, how = ours(row)
    print(f"{row['where']} {row.controller} {row.quantity}: before {row.before:.6f}, ours {value:.6f} ({how}), "
          f"tolerance {row.tol:.4g}")
    assert np.isfinite(value) and abs(value - row.before) <= row.tol
