"""The fitting table's static tipping angles and the optional minimum rearward tipping angle."""

import json

import pytest
from conftest import visible_text

from wheeliekit.cli import main
from wheeliekit.models.stability import static_stability
from wheeliekit.reports.fitting_pages import write_fitting
from wheeliekit.robustness.fitting import FITTING_COLUMNS, fitting_table

OFFSETS = [0.0, 0.05]


@pytest.fixture(scope="module")
def tables(nominal):
    plain = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, OFFSETS, curbs=False)
    strict = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, OFFSETS, min_rear_stability=10.0, curbs=False)
    return plain, strict


def test_each_row_carries_the_tipping_angles_at_its_offset(nominal, tables):
    plain, _ = tables
    for _, row in plain.frame.iterrows():
        s = static_stability(nominal.replace(**{"user.offset": row["offset"]}))
        assert row["rear_stability_deg"] == pytest.approx(s.rear_tip_deg, rel=1e-12)
        assert row["forward_stability_deg"] == pytest.approx(s.forward_tip_deg, rel=1e-12)
    assert "stability_ok" not in plain.frame
    assert set(plain.frame.columns) <= set(FITTING_COLUMNS)
    assert list(plain.frame["ok"]) == list(plain.frame["torque_ok"] & plain.frame["ocp_feasible"]
                                           & plain.frame["margin_ok"])


def test_a_minimum_rear_tipping_angle_enters_the_verdict(tables):
    plain, strict = tables
    f = strict.frame
    # The default user tips backward at 8.9° with the axle under the shoulder, 12.9° at +5 cm.
    assert list(f["stability_ok"]) == [False, True]
    assert list(f["ok"]) == list(plain.frame["ok"] & f["stability_ok"])
    assert plain.frame["ok"].iloc[0] and not f["ok"].iloc[0]
    assert list(f.columns)[-2:] == ["stability_ok", "ok"]
    assert strict.ranges["n_ok"].iloc[0] == f["ok"].sum()


def test_to_dict_and_pages_carry_the_new_columns(tables, tmp_path):
    _, strict = tables
    d = strict.to_dict()
    assert d["min_rear_stability"] == 10.0 and len(d["rows"]) == len(OFFSETS)
    assert {"rear_stability_deg", "forward_stability_deg", "stability_ok"} <= d["rows"][0].keys()
    files = write_fitting(strict, tmp_path)
    header = open(files["fitting_csv"]).readline()
    assert "rear_stability_deg" in header and "stability_ok" in header
    text = visible_text(open(files["html"], encoding="utf-8").read())
    assert "rear_stability_deg" in text and "minimum rearward tipping angle 10°" in text


def run(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_min_rear_stability(tmp_path, capsys, tables):
    _, strict = tables
    code, out, _ = run(capsys, "fitting", "--offsets", "0:0.05:2", "--min-rear-stability", "10", "--no-curbs", "--json",
                       "--out", tmp_path / "f")
    payload = json.loads(out)
    assert code == 0 and payload["min_rear_stability"] == 10.0
    assert [r["stability_ok"] for r in payload["rows"]] == [False, True]
    assert [r["rear_stability_deg"] for r in payload["rows"]] == strict.frame["rear_stability_deg"].tolist()
    for bad, message in (("nan", "--min-rear-stability = nan"), ("95", "--min-rear-stability = 95.0")):
        code, _, err = run(capsys, "fitting", "--min-rear-stability", bad, "--out", tmp_path / "never")
        assert code == 2 and message in err and err.count("\n") == 1 and not (tmp_path / "never").exists()
