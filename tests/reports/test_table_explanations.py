"""Every Table 6.x row of the reproduction outside its tolerance is explained: the cells the readings
data file (wheeliekit/data/seed001_table_readings.json) explains are exactly those that would
otherwise be ``differs``. Cheap: the rows are rebuilt by ``_table_row`` from the reproduction table
recorded from the released program (data/reproduction_recorded.csv), not re-simulated."""

import re
from pathlib import Path

import pandas as pd
import pytest

from wheeliekit.reports import reproduce
from wheeliekit.reports import table_readings

RECORDED = Path(__file__).parent / "data" / "reproduction_recorded.csv"
KEY = re.compile(r"Table 6\.(\d) (\w+) (\w+) \[(\w+)-(\d)\]")
BOUND = re.compile(r"censored: ([≥≤]) ([-0-9.e+]+)")


def recorded_cells() -> list[dict]:
    """The Table 6.x rows of the recorded reproduction as results.csv rows (limit, censoring)."""
    table = pd.read_csv(RECORDED, dtype={"seed": str})
    cells = []
    for _, row in table[table["quantity"].str.startswith("Table 6.")].iterrows():
        number, controller, quantity, mode, condition = KEY.fullmatch(row["quantity"]).groups()
        bound = BOUND.search(row["interpretation"])
        censored = {"≥": "upper", "≤": "lower"}[bound.group(1)] if bound else ""
        limit = float(bound.group(2)) if bound else float(row["reproduced"])
        cells.append({"number": f"6{number}", "controller": controller, "quantity": quantity, "mode": mode,
                      "condition": condition, "printed": float(row["published"]), "limit": limit,
                      "limit_censored": censored or float("nan")})
    return cells


def verdicts_without_stored(monkeypatch, stored: dict) -> dict:
    """{row quantity: (verdict, explanation)} of every recorded Table 6.x cell with ``stored`` as
    the readings data file."""
    monkeypatch.setattr(table_readings, "stored", lambda: stored)
    rows = {}
    for c in recorded_cells():
        row = reproduce._table_row(c["number"], c, [c["quantity"]])
        rows[row["quantity"]] = (row["verdict"], row["explanation"])
    return rows


def test_no_table_row_differs_unexplained(monkeypatch):
    rows = verdicts_without_stored(monkeypatch, table_readings.stored())
    unexplained = [q for q, (v, e) in rows.items() if v == "differs" or (v != "within" and not e)]
    assert not unexplained, unexplained
    print(pd.Series([v for v, _ in rows.values()]).value_counts().to_string())


def test_the_data_file_covers_exactly_the_cells_that_would_differ(monkeypatch):
    data = table_readings.stored()
    bare = verdicts_without_stored(monkeypatch, {})
    differing = {q for q, (v, _) in bare.items() if v == "differs"}
    print(f"{len(differing)} cells differ without the readings; the data file explains {len(data['cells'])}")
    assert set(data["cells"]) == differing
    assert data["differing"] == len(differing)
    assert all(c["explanation"] for c in data["cells"].values())


def test_removing_one_entry_leaves_its_row_differing(monkeypatch):
    data = table_readings.stored()
    dropped = sorted(data["cells"])[0]
    rows = verdicts_without_stored(monkeypatch, {**data, "cells": {k: v for k, v in data["cells"].items()
                                                                   if k != dropped}})
    assert rows[dropped] == ("differs", "")
    assert [q for q, (v, _) in rows.items() if v == "differs"] == [dropped]


def test_a_within_row_takes_no_stored_explanation(monkeypatch):
    data = table_readings.stored()
    cells = recorded_cells()
    within = next(c for c in cells if reproduce._table_row(c["number"], c, [c["quantity"]])["verdict"] == "within")
    key = table_readings.cell_key(f"6.{within['number'][1]}", within["controller"], within["quantity"],
                                  within["mode"], within["condition"])
    fake = {**data, "cells": {**data["cells"], key: {"explanation": "should not be shown"}}}
    monkeypatch.setattr(table_readings, "stored", lambda: fake)
    row = reproduce._table_row(within["number"], within, [within["quantity"]])
    assert (row["verdict"], row["explanation"]) == ("within", "")


def test_every_reading_names_its_passage_and_counts_its_cells():
    data = table_readings.stored()
    assert set(data["readings"]) == set(table_readings.READINGS)
    assert data["command"] == table_readings.COMMAND
    for name, r in data["readings"].items():
        assert r["passage"] and r["changes"], name
        measured = sum(c["values"][name]["within"] for c in data["cells"].values())
        assert r["within_of_differing"] == measured, name
    assert data["readings"]["shipped"]["within_of_differing"] == 0


@pytest.mark.parametrize("key, reading", [("Table 6.4 pi user_mass [joystick-2]", "sat-19.2V")])
def test_a_reading_recomputed_gives_what_the_data_file_claims(key, reading):
    """Printed 82 kg (Table 6.4, PI, Joystick condition 2); shipped criterion 114.6 kg; with the
    motors saturating at 19.2 V (§6.1's 80 % rule) the data file claims 81.8 kg, within ±10 %."""
    from wheeliekit.control.balance_designs import design_balance, plant_params
    from wheeliekit.reports import verdicts
    from wheeliekit.robustness.balance_limits import limit_rows

    claimed = table_readings.stored()["cells"][key]
    spec = table_readings.reading_spec("64", table_readings.READINGS[reading])
    params = plant_params(spec.model)
    law = design_balance("pi", "joystick", spec.design_plant or spec.model, None, params)
    row, = limit_rows("6.4", law, "joystick", params, cells={("2", "user_mass")},
                      criterion=spec.criterion.balance_criterion(), certify=False)
    shipped, = limit_rows("6.4", law, "joystick", params, cells={("2", "user_mass")}, certify=False)
    print(f"{key}: printed {claimed['published']} kg, shipped criterion {shipped['limit']:.1f} kg, "
          f"{reading} {row['limit']:.1f} kg (data file {claimed['values'][reading]['limit']:.1f}), "
          f"tolerance {verdicts.ROBUSTNESS_LIMIT.text()}")
    assert row["limit"] == pytest.approx(claimed["values"][reading]["limit"], rel=1e-6)
    assert shipped["limit"] == pytest.approx(claimed["values"]["shipped"]["limit"], rel=1e-6)
    assert verdicts.ROBUSTNESS_LIMIT.holds(82.0, row["limit"])
    assert not verdicts.ROBUSTNESS_LIMIT.holds(82.0, shipped["limit"])
