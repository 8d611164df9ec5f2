"""The fitting ranges say what ends each side (a criterion, or the grid's edge), recommend an offset, and
read a clinic's own users from a CSV file; the page speaks metres and labels the users by BMI."""

import json

import numpy as np
import pandas as pd
import pytest
from conftest import page_figures, visible_text

from wheeliekit.cli import main
from wheeliekit.errors import ConfigError
from wheeliekit.reports.fitting_pages import fitting_page, range_sentences
from wheeliekit.robustness.fitting import CRITERION_NAMES, GRID_EDGE, RANGE_COLUMNS, fitting_table, read_users

WIDE = np.round(np.linspace(-0.15, 0.10, 11), 6)


@pytest.fixture(scope="module")
def wide(nominal):
    return fitting_table(nominal, [(1.60, 51.2, "Anna"), (1.83, 82.0)], 60.0, 0.05, WIDE, curbs=False)


def test_each_side_of_the_range_names_the_criterion_that_ends_it(wide):
    assert set(wide.ranges.columns) <= set(RANGE_COLUMNS)
    f = wide.frame
    for r in wide.ranges.itertuples(index=False):
        rows = f[f["user"] == r.user].reset_index(drop=True)
        lo = int(np.flatnonzero(rows["offset"] == r.offset_min)[0])
        hi = int(np.flatnonzero(rows["offset"] == r.offset_max)[0])
        below, above = rows.loc[lo - 1], rows.loc[hi + 1]
        assert not r.low_at_grid_edge and not r.high_at_grid_edge
        failing = {name for c, name in CRITERION_NAMES.items() if c in rows and pd.notna(below[c]) and not below[c]}
        assert set(r.limit_low_by.split("+")) == failing
        # below: the chair tips back at rest on a 1:12 ramp before its margin runs out; above: the motor
        assert "tipping" in r.limit_low_by.split("+") and r.limit_high_by == "motor"
        assert not below["ok"] and not above["ok"]
        ok = rows.loc[rows["ok"], "offset"].to_numpy()
        middle = (r.offset_min + r.offset_max) / 2
        assert r.recommended_offset in ok
        assert abs(r.recommended_offset - middle) == pytest.approx(np.min(np.abs(ok - middle)))
    assert wide.ranges["user"].iloc[0] == "Anna: 1.60 m / 51 kg (BMI 20)"
    assert wide.ranges["bmi"].iloc[1] == pytest.approx(82.0 / 1.83 ** 2)


def test_a_range_at_the_grid_edge_says_so(nominal):
    t = fitting_table(nominal, [(1.83, 82.0)], 60.0, 0.05, [-0.02, 0.0, 0.02, 0.04], curbs=False)
    r = t.ranges.iloc[0]
    assert r["offset_min"] == -0.02 and r["low_at_grid_edge"] and r["limit_low_by"] == GRID_EDGE
    assert not r["high_at_grid_edge"] and r["limit_high_by"] == "motor"
    assert r["recommended_offset"] == 0.0 and r["tolerance_m"] == pytest.approx(0.04)  # −0.02…+0.02


def test_a_range_of_one_offset_says_it_has_no_tolerance(nominal):
    t = fitting_table(nominal, [(1.83, 110.0, "Ben")], 60.0, 0.05, [-0.04, -0.01, 0.02], curbs=False)
    r = t.ranges.iloc[0]
    assert r["n_ok"] == 1 and r["offset_min"] == r["offset_max"] == -0.01 and r["tolerance_m"] == 0.0
    assert (r["limit_low_by"], r["limit_high_by"]) == ("tipping", "motor")
    sentence = range_sentences(t.ranges)[0]
    print(sentence)
    assert sentence.startswith("Ben: 1.83 m / 110 kg (BMI 33): only -0.010 m fits — no tolerance")
    assert "no tolerance" in visible_text(fitting_page(t).render())


def test_the_page_is_in_metres_and_says_what_ends_each_range(wide):
    html = fitting_page(wide).render()
    figures = page_figures(html)
    assert figures, "the page draws its heat maps"
    for figure in figures:
        x_title, y_title = figure["layout"]["xaxis"]["title"]["text"], figure["layout"]["yaxis"]["title"]["text"]
        assert x_title.startswith("shoulder–axle offset [m]") and "[cm]" not in x_title
        assert y_title == "user: stature / mass (BMI)"
        assert "Anna: 1.60 m / 51 kg (BMI 20)" in figure["data"][0]["y"]
    text = visible_text(html)
    assert "limit_low_by" in text and "recommended_offset" in text and "limited below by tipping" in text
    assert "Anna: 1.60 m / 51 kg (BMI 20)" in text and "[cm]" not in text


def test_read_users_reads_mass_or_bmi_and_a_name(tmp_path):
    f = tmp_path / "clinic.csv"
    f.write_text("name,stature,mass,bmi\nAnna,1.60,,20\nBert,1.83,82,\n\n,1.75,70,\n")
    assert read_users(f) == [(1.60, pytest.approx(51.2), "Anna"), (1.83, 82.0, "Bert"), (1.75, 70.0, None)]
    g = tmp_path / "bmi_only.csv"
    g.write_text("Stature,BMI\n1.7,25\n")
    assert read_users(g) == [(1.7, pytest.approx(72.25), None)]


@pytest.mark.parametrize("text, message", [
    (None, "cannot read the file"),
    ("height,mass\n1.7,70\n", "expected a CSV header with stature"),
    ("stature,name\n1.7,A\n", "expected a CSV header with stature"),
    ("stature,mass\n", "no users"),
    ("stature,mass\n1.7,heavy\n", "line 2: stature, mass and bmi must be numbers"),
    ("stature,mass,bmi\n1.7,,\n", "line 2: give a mass"),
    ("stature,mass\nnan,70\n", "must be finite numbers"),
])
def test_read_users_refuses_a_bad_file_with_one_message(tmp_path, text, message):
    f = tmp_path / "users.csv"
    if text is not None:
        f.write_text(text)
    with pytest.raises(ConfigError, match=message):
        read_users(f)


def test_cli_users_file(tmp_path, capsys):
    f = tmp_path / "clinic.csv"
    f.write_text("name,stature,mass\nBert,1.83,82\n")
    code = main(["fitting", "--users", str(f), "--offsets", "-0.02:0.0:3", "--no-curbs", "--json",
                 "--out", str(tmp_path / "o")])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0 and payload["ranges"][0]["user"] == "Bert: 1.83 m / 82 kg (BMI 24)"
    assert payload["ranges"][0]["low_at_grid_edge"] is True and payload["ranges"][0]["limit_low_by"] == "grid edge"
    assert (tmp_path / "o" / "fitting_ranges.csv").exists()


@pytest.mark.parametrize("text, extra, message", [
    ("stature,mass\n1.7,heavy\n", [], "must be numbers"),
    ("name,stature,mass\nTall,3.0,80\n", [], "Tall: user.stature = 3.0 is not allowed"),
    ("stature,mass\n1.7,70\n", ["--population"], "not with --population"),
    (None, [], "cannot read the file"),
])
def test_cli_bad_users_file_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, text, extra, message):
    f = tmp_path / "users.csv"
    if text is not None:
        f.write_text(text)
    code = main(["fitting", "--users", str(f), *extra, "--out", str(tmp_path / "never")])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and message in err
    assert not (tmp_path / "never").exists()
