"""The fitting table's static tipping angles and its rearward tipping criterion: by default the
steepest slope asked for (a 1:12 ramp unless --ramp) plus a 1° margin, or a minimum given."""

import json
import math

import pytest
from conftest import visible_text

from wheeliekit.cli import main
from wheeliekit.models.stability import static_stability
from wheeliekit.reports.fitting_pages import write_fitting
from wheeliekit.robustness.fitting import FITTING_COLUMNS, fitting_table, required_rear_stability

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
    assert set(plain.frame.columns) <= set(FITTING_COLUMNS)
    assert list(plain.frame["ok"]) == list(plain.frame["torque_ok"] & plain.frame["ocp_feasible"]
                                           & plain.frame["margin_ok"] & plain.frame["stability_ok"])


def test_by_default_a_chair_must_not_tip_back_on_a_1_in_12_ramp_with_a_degree_to_spare(tables):
    plain, _ = tables
    one_in_twelve = math.degrees(math.atan(1 / 12))  # 4.764°
    print(f"default required rearward tipping angle: ours {plain.min_rear_stability:.4f}°, "
          f"a 1:12 ramp {one_in_twelve:.4f}° + 1°")
    assert plain.min_rear_stability == pytest.approx(one_in_twelve + 1.0, abs=1e-12)
    assert plain.rear_stability_basis == "a 1:12 ramp (4.76°) + 1° margin"
    assert required_rear_stability(4.8, 2.0) == pytest.approx(6.8)  # a required ramp replaces the 1:12 slope
    assert list(plain.frame["stability_ok"]) == list(plain.frame["rear_stability_deg"] >= plain.min_rear_stability)


def test_the_defaults_refuse_an_offset_that_tips_back_at_rest_on_a_ramp(nominal, tmp_path, capsys):
    """The nominal user at −0.05 m tips backward at 4.73°, below a 1:12 ramp (4.76°): within the 60 N·m
    motor, feasible and with its 0.057 m margin, it is still not a fitting."""
    code, out, _ = run(capsys, "fitting", "--offsets", "-0.05:-0.03:3", "--no-curbs", "--json", "--out", tmp_path / "f")
    payload = json.loads(out)
    rows = payload["rows"]
    assert code == 0 and [round(r["rear_stability_deg"], 2) for r in rows] == [4.73, 5.56, 6.39]
    first = rows[0]
    assert first["torque_ok"] and first["ocp_feasible"] and first["margin_ok"]
    assert not first["stability_ok"] and not first["ok"]
    assert [r["ok"] for r in rows] == [False, False, True]  # 5.56° < 5.76°: one degree short of the reserve
    assert payload["ranges"][0]["limit_low_by"] == "tipping" and payload["ranges"][0]["offset_min"] == -0.03
    code, out, _ = run(capsys, "fitting", "--offsets", "-0.05:-0.03:3", "--no-curbs", "--tipping-margin", "0",
                       "--json", "--out", tmp_path / "g")
    assert code == 0 and [r["ok"] for r in json.loads(out)["rows"]] == [False, True, True]
    # the how-to's figures: the range with a 0°, 1° and 2° reserve over a 1:12 ramp
    grid = [round(-0.05 + 0.01 * k, 2) for k in range(10)]
    ranges = {m: fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, grid, tipping_margin=m).ranges.iloc[0]
              for m in (0.0, 1.0, 2.0)}
    assert {m: (r["offset_min"], r["offset_max"]) for m, r in ranges.items()} == {
        0.0: (-0.04, 0.03), 1.0: (-0.03, 0.03), 2.0: (-0.02, 0.03)}
    code, _, err = run(capsys, "fitting", "--min-rear-stability", "10", "--tipping-margin", "2", "--out",
                       tmp_path / "never")
    assert code == 2 and "--tipping-margin" in err and err.count("\n") == 1 and not (tmp_path / "never").exists()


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


def test_the_reports_how_tos_ramp_figures(nominal):
    """"Reports and the fitting table": the nominal user at 60 N·m holds 2.3° each way at −0.05 m, rising
    to 4.6° at +0.02 m, each search ended by the gains' speed error; a 1:12 ramp both ways leaves no offset."""
    grid = [-0.05, -0.02, 0.0, 0.02]
    table = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, grid, min_ramp=4.8)
    f = table.frame
    print(f[["offset", "max_ramp_up_deg", "max_ramp_down_deg", "ramp_up_by", "ramp_down_by"]].to_string())
    assert round(f["max_ramp_deg"].iloc[0], 1) == 2.3 and round(f["max_ramp_deg"].iloc[-1], 1) == 4.6
    assert (f["ramp_up_by"] == "speed (controller)").all() and not f["ramp_ok"].any()
    assert table.ranges["n_ok"].iloc[0] == 0


@pytest.mark.slow
def test_the_reports_how_tos_curb_figures(nominal):
    """The same how-to's highest curbs from 0.3 m at 60 N·m (to 1 cm), the casters over: 0.078 m at −0.05,
    0.133 m at −0.02, 0.143 m at 0, 0.078 m at +0.02, none at +0.04; the whole chair: 0.039, 0.058, 0.072,
    0.078 m; --curb 0.06 leaves −0.01…+0.02 m."""
    grid = [round(-0.05 + 0.01 * k, 2) for k in range(10)]
    table = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, grid, min_curb=0.06)
    casters = dict(zip(table.frame["offset"], table.frame["casters_over_m"]))
    whole = dict(zip(table.frame["offset"], table.frame["max_curb_m"]))
    print(casters, whole)
    for offset, height in ((-0.05, 0.078), (-0.02, 0.133), (0.0, 0.143), (0.02, 0.078), (0.04, 0.0)):
        assert casters[offset] == pytest.approx(height, abs=0.002), offset
    for offset, height in ((-0.05, 0.039), (-0.02, 0.058), (0.0, 0.072), (0.02, 0.078), (0.04, 0.0)):
        assert whole[offset] == pytest.approx(height, abs=0.002), offset
        assert whole[offset] <= casters[offset]
    r = table.ranges.iloc[0]
    assert (r["offset_min"], r["offset_max"]) == (-0.01, 0.02)
