"""The reproduction table's judgement (published kind, tolerance, verdict) and the index summary,
on small hand-made rows (the installed report is checked in test_reproduce_and_browser.py)."""

import pandas as pd

import re

import pytest
from conftest import visible_text

from wheeliekit.reports.reproduce import EXPLANATIONS, PLANT_DESCRIPTIONS, _row, _table_row, calibrated
from wheeliekit.reports.reproduction_index import index_page, ordered, summary
from wheeliekit.reports.verdicts import TOLERANCES, Tolerance, verdict


def test_a_bound_is_judged_as_a_bound():
    assert verdict(2000.0, 2100.0, "lower-bound", Tolerance(rel=0.1)) == "within"
    assert verdict(2000.0, 1990.0, "lower-bound", Tolerance(rel=0.1)) == "differs"  # below '+2000'
    assert verdict(1.0, 0.77, "upper-bound", TOLERANCES["rise_time"]) == "within"  # 'less than a second'
    assert verdict(1.0, 1.1, "upper-bound", TOLERANCES["rise_time"]) == "differs"
    assert verdict(964.3, 856.1, "value", None, "uncalibrated") == "explained"


def test_seed000_rows_take_the_tests_tolerance_and_the_published_kind():
    r = _row("000 lift-off", "J", "000", "paper §5.2", 964.3, 964.3 * 1.029, "N²·s", "agile2009-nominal")
    assert (r["tolerance"], r["verdict"], r["published_kind"]) == ("±3 %", "within", "value")
    r = _row("000 lift-off", "J", "000", "paper §5.2", 964.3, 964.3 * 1.031, "N²·s", "agile2009-nominal")
    assert r["verdict"] == "differs"
    r = _row("000 lift-off", "rise_time", "000", "paper §5.2", 1.0, 0.77, "s", "agile2009-nominal")
    assert r["published_kind"] == "upper-bound" and r["verdict"] == "within"
    r = _row("000 closed loop", "tuned J / open-loop J", "000", "§5.3", 1000.2 / 964.3, 1.029, "-",
             "agile2009-nominal")
    assert r["published_kind"] == "derived" and r["tolerance"] == "1–1.06" and r["verdict"] == "within"


def test_table_cells_censored_or_printed_as_more_than():
    cell = {"controller": "smc", "mode": "joystick", "condition": "1", "quantity": "chassis_mass",
            "printed": 2000.0, "limit": 200.0, "limit_censored": "upper"}
    r = _table_row("64", pd.Series(cell), ["user_mass", "chassis_mass", "l3", "l4"])
    # '+2000' is a lower bound; ours is stable to the top of its 200 kg search: not comparable
    assert r["published_kind"] == "lower-bound" and r["verdict"] == "explained" and pd.isna(r["reproduced"])
    assert "≥ 200.0 (search bound)" in r["interpretation"] and "calibrated" in r["interpretation"]
    r = _table_row("64", pd.Series({**cell, "limit": 2500.0}), ["chassis_mass"])
    assert r["verdict"] == "within"  # stable beyond 2500 kg meets 'more than 2000'
    r = _table_row("61", pd.Series({"controller": "pi", "mode": "freerun", "condition": "1",
                                    "quantity": "chassis_longitudinal_lean", "printed": 0.229, "limit": 0.222,
                                    "limit_censored": float("nan")}), ["chassis_longitudinal_lean"])
    assert (r["tolerance"], r["verdict"], r["unit"]) == ("±0.02 rad", "within", "rad")


CALIBRATED_WORD = re.compile(r"\bcalibrated\b")


@pytest.mark.parametrize("plant, expected", [("agile2009-nominal", True), ("agile2009-literal", False),
                                             ("thesis-linear", False), ("derived", False), ("derived-fit", True)])
def test_a_row_says_calibrated_exactly_when_its_plant_is(plant, expected):
    # agile2009-nominal carries Jc ×1.2706 and derived-fit three fitted inertias; the others none
    assert calibrated(plant) is expected
    r = _row("000 closed loop", "tuned K1", "000", "§3.2", -200.0, -190.0, "N·m per unit", plant, "our restrictions")
    assert r["interpretation"].startswith(plant + " (")
    assert bool(CALIBRATED_WORD.search(r["interpretation"])) is expected, r["interpretation"]
    cell = pd.Series({"controller": "pi", "mode": "freerun", "condition": "1", "quantity": "chassis_longitudinal_lean",
                      "printed": 0.229, "limit": 0.222, "limit_censored": ""})
    if plant in ("derived", "derived-fit"):
        r = _table_row("61", cell, ["chassis_longitudinal_lean"], plant=plant)
        assert bool(CALIBRATED_WORD.search(r["interpretation"])) is expected, r["interpretation"]


def test_every_known_plant_is_described_and_an_unknown_one_is_refused():
    assert set(PLANT_DESCRIPTIONS) == {"agile2009-nominal", "agile2009-literal", "thesis-linear", "derived",
                                       "derived-fit"}
    with pytest.raises(KeyError):
        _row("000 lift-off", "J", "000", "§5.2", 964.3, 964.3, "N²·s", "calibrated")


def _rows():
    rows = [_row("000 lift-off", "J", "000", "§5.2", 964.3, 964.3, "N²·s", "agile2009-nominal"),
            _row("000 lift-off", "J (literal reconstruction)", "000", "§5.2", 964.3, 856.1, "N²·s", "agile2009-literal",
                 tol=None, explanation="uncalibrated")]
    for ctrl, mode, lim in (("lqr", "joystick", 0.30), ("pi", "indoor", 0.10), ("pi", "freerun", 0.2)):
        rows.append(_table_row("62", pd.Series({"controller": ctrl, "mode": mode, "condition": "1",
                                                "quantity": "user_longitudinal_lean", "printed": 0.2, "limit": lim,
                                                "limit_censored": ""}), ["user_longitudinal_lean"]))
    return rows


def test_rows_in_the_seeds_order_and_the_summary_counts_equal_the_table():
    table = ordered(list(reversed(_rows())))
    assert list(table["seed"]) == ["000", "000", "001", "001", "001"]
    assert [q.split()[2] for q in table["quantity"][2:]] == ["pi", "pi", "lqr"]  # thesis order: PI first
    counts = summary(table)
    total = counts.iloc[-1]
    assert total["rows"] == len(table)
    for v in ("within", "explained", "differs"):
        assert total[v] == (table["verdict"] == v).sum()


def test_index_opens_with_the_summary_and_links():
    html = index_page(ordered(_rows()), [("Lift-off", "liftoff/liftoff.html")], EXPLANATIONS).render()
    links, counts = html.index('href="liftoff/liftoff.html"'), html.index("Summary: rows per seed")
    largest, full = html.index("The five largest differences"), html.index("Reproduction table (grouped")
    assert links < counts < largest < full
    assert "difference_pct [%]" in visible_text(html) and "data-filter-table" in html and "[(" not in html
