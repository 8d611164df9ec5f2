"""A limit at the edge of its search is censored — in CSV a companion column, on every page
"≥ top (search bound)" — and the certified searches stay inside the parameters' allowed ranges."""

import math

import pandas as pd
import pytest
from conftest import visible_text

from wheeliekit.control.balance_designs import plant_params
from wheeliekit.robustness.balance_limits import search_ranges, shown, thesis_layout
from wheeliekit.robustness.certified_limits import CERTIFIED_BY, allowed_range
from wheeliekit.robustness.limits import censored_text
from wheeliekit.sweeps import load_spec, run_study

BASE = plant_params("derived-fit")
FREERUN_SMC = """
[study]
name = "table-6.4-freerun-smc"
plant = "balance"
task = "limits"
table = "6.4"
controllers = ["smc"]
modes = ["freerun"]
model = "derived-fit"
"""


def test_censored_text():
    assert censored_text(3.0, "upper") == "≥ 3.0 (search bound)"
    assert censored_text(80.0, "lower") == "≤ 80.0 (search bound)"
    assert censored_text(0.3791, "upper") == "≥ 0.3791 (search bound)"
    assert censored_text(0.3791, "") == 0.3791


@pytest.mark.parametrize("table", ["6.1", "6.2", "6.3", "6.4"])
def test_certified_searches_stay_inside_the_allowed_range(table):
    ranges = search_ranges(table, BASE)
    print(ranges.to_string())
    certified = ranges.dropna(subset=["certified_to"])
    assert len(certified) == (4 if table == "6.4" else 1)
    assert (certified["certified_to"] <= certified["allowed_to"]).all()
    assert (certified["certified_from"] >= certified["allowed_from"]).all()
    if table == "6.4":  # l3 was searched to 3.0 m, the masses to 2500 kg: now the allowed maxima
        top = certified.set_index("searched")["certified_to"]
        assert top.to_dict() == {n: allowed_range(n)[1] for n in ("m4", "m3", "l3", "l4")}


@pytest.fixture(scope="module")
def freerun_smc(tmp_path_factory):
    """Table 6.4, Freerun condition 2, sliding mode: certified (LP) over every allowed l3, l4 and mass."""
    from wheeliekit.reports.sweep_pages import export_study
    tmp = tmp_path_factory.mktemp("censored")
    (tmp / "study.toml").write_text(FREERUN_SMC)
    run_study(load_spec(tmp / "study.toml"), tmp / "out", workers=1)
    export_study(tmp / "out")
    return tmp / "out"


def test_a_search_bound_is_censored_in_csv_and_shown_as_a_bound(freerun_smc):
    frame = pd.read_csv(freerun_smc / "results.csv")
    print(frame[["quantity", "limit", "limit_censored", "certified", "certified_censored", "certified_by"]])
    # before: l3 certified = 3.0 m (the search's top, three times l3's allowed 1.0 m), masses 2500 kg
    assert (frame["certified_censored"] == "upper").all()
    assert sorted(frame["certified"]) == sorted(allowed_range(n)[1] for n in ("m4", "m3", "l3", "l4"))
    assert (frame["certified_by"] == "LP~, not LE: FR").all()  # LP~: the sliding mode (legend)
    assert all(code in CERTIFIED_BY for code in ("LP~", "not LE", "FR"))
    summary = pd.read_csv(freerun_smc / "summary.csv")
    cells = summary["freerun-2 certified"].tolist()
    print(cells)
    assert all(isinstance(c, str) and c.startswith("≥ ") and c.endswith(" (search bound)") for c in cells)
    text = visible_text((freerun_smc / "results.html").read_text(encoding="utf-8"))
    assert text.count("(search bound)") >= 2 * len(frame)  # the layout and the results table
    assert "Search ranges" in text and "certified_by: the codes" in text


def test_every_censored_value_of_a_layout_is_text():
    frame = pd.DataFrame([
        {"controller": "lqr", "mode": "indoor", "condition": "1", "quantity": "user_mass", "limit": 80.0,
         "limit_censored": "lower", "printed": 100.0, "diff": math.nan, "certified": 250.0,
         "certified_censored": "upper", "certified_by": "LP"},
        {"controller": "lqr", "mode": "joystick", "condition": "3", "quantity": "user_mass", "limit": 214.2,
         "limit_censored": "", "printed": 252.0, "diff": -37.8, "certified": 250.0,
         "certified_censored": "upper", "certified_by": "LP"}])
    layout = thesis_layout(frame).iloc[0]
    assert layout["indoor-1 limit"] == "≤ 80.0 (search bound)"
    assert layout["indoor-1 certified"] == layout["joystick-3 certified"] == "≥ 250.0 (search bound)"
    assert layout["joystick-3 limit"] == pytest.approx(214.2)  # a result stays a number
    assert shown(frame)["limit"].tolist() == ["≤ 80.0 (search bound)", 214.2]
