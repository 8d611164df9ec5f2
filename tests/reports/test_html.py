import re

import pandas as pd
import plotly.graph_objects as go
import pytest
from conftest import page_figures, visible_text

from wheeliekit.reports.html import Page, dumps, header_unit, report_folder


def _chart_page(title="chart page"):
    page = Page(title)
    page.chart("chart", go.Figure(go.Scatter(x=[0, 1], y=[1, 2])))
    return page


def test_page_is_offline_and_escapes_labels():
    nasty = '<script>alert("x")</script>'
    page = Page(f"title {nasty}")
    page.chart("chart", go.Figure(go.Scatter(x=[0, 1], y=[1, 2], name=nasty)))
    page.table("table", pd.DataFrame({"name": [nasty], "v": [1.5]}))
    html = page.render()
    assert nasty not in html  # neither in the title, the table nor the chart JSON
    assert "&lt;script&gt;" in html
    assert len(html) < 100_000 and not re.search(r"(href|src)=\"(https?:)?//", html)
    scripts = re.findall(r"<script([^>]*)>", html)
    # every executable script is a file of the folder; the rest are inert JSON data blocks
    assert all('src="assets/' in s or 'type="application/json"' in s for s in scripts), scripts
    csp = re.search(r'Content-Security-Policy" content="([^"]+)"', html).group(1)
    assert "default-src 'none'" in csp and "script-src 'self';" in csp
    assert "unsafe-eval" not in csp and "'unsafe-inline'" not in csp.split("script-src")[1].split(";")[0]


def test_one_plotly_copy_per_report_folder_and_none_without_charts(tmp_path):
    with report_folder(tmp_path):
        (tmp_path / "a").mkdir()
        _chart_page().write(tmp_path / "a" / "a.html")
        (tmp_path / "b" / "c").mkdir(parents=True)
        _chart_page().write(tmp_path / "b" / "c" / "c.html")
        Page("no charts").table("t", pd.DataFrame({"x": [1]})).write(tmp_path / "plain.html")
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*.js")) == [
        "assets/plotly.min.js", "assets/report.js"]
    assert 'src="../../assets/plotly.min.js"' in (tmp_path / "b" / "c" / "c.html").read_text()
    plain = (tmp_path / "plain.html").read_text()
    assert "plotly.min.js" not in plain and 'src="assets/report.js"' in plain


def test_a_standalone_page_gets_its_own_assets(tmp_path):
    _chart_page().write(tmp_path / "liftoff.html")
    assert (tmp_path / "assets" / "plotly.min.js").stat().st_size > 1_000_000
    assert 'src="assets/plotly.min.js"' in (tmp_path / "liftoff.html").read_text()


def test_headers_show_real_units_only_and_parameters_are_rounded():
    assert header_unit("N·m") == "N·m"
    for placeholder in ("-", "", "(unit)", "(as the searched quantity)", "rad, kg or m", "(parameter)",
                        "as the parameter", "see unit"):
        assert header_unit(placeholder) == ""
    page = Page("p").table("t", pd.DataFrame({"published": [1.0], "tau": [2.0]}),
                           {"published": ("(unit)", "printed value"), "tau": ("N·m", "torque")})
    page.parameters("coefficients", {"a": 0.1 + 0.2, "K": [-346.42000000000002, 1 / 3]})
    html = page.render()
    assert "[(" not in visible_text(html) and "tau [N·m]" in visible_text(html)
    assert "0.30000000000000004" not in html and "0.3</td>" in html and "[-346.42, 0.333333]" in html


def test_wide_tables_scroll_in_their_own_box_and_rows_filter():
    frame = pd.DataFrame({"verdict": ["within", "differs"], "x": [1.0, 2.0]})
    html = Page("p").table("t", frame, filter_by="verdict", row_class="verdict").render()
    assert re.search(r'<div class="scroll">\s*<table', html)
    assert 'data-filter-col="0"' in html and '<tr class="row-differs">' in html


def test_dumps_is_strict_json():
    assert dumps({"a": float("nan"), "b": [float("inf")]}) == '{"a": null, "b": [null]}'


def test_a_custom_users_liftoff_page_states_the_user_and_skips_the_paper(nominal, nominal_liftoff):
    from wheeliekit.models.trunk import compose_trunk
    from wheeliekit.ocp import solve_liftoff
    from wheeliekit.reports.liftoff_pages import liftoff_page

    text = visible_text(liftoff_page(nominal_liftoff, drawing=compose_trunk(nominal).points, params=nominal).render())
    assert "agile2009-nominal: 75 kg, 1.75 m" in text and "Beside the paper (§5.2)" in text
    assert "upper-bound" in text  # 'less than a second' is a bound
    me = nominal.replace(**{"user.mass": 95.0, "user.offset": 0.04})
    html = liftoff_page(solve_liftoff(me, {"torque_max": 80.0}), drawing=compose_trunk(me).points, params=me).render()
    text = visible_text(html)
    assert "your user and chair (based on agile2009-nominal): 95 kg, 1.75 m, shoulder–axle offset +0.04 m" in text
    assert "Beside the paper (§5.2)" not in text and "Not compared" in text
    assert "Computed for this user and chair" in text and "user.mass" in text
    assert "Bounds, lift-off torque and travel" in text and "travel_m" in text and "τ_nf headroom" in text
    assert len(page_figures(html)) == html.count('data-chart="plotly"') == 2 and "Fig. 4" in text


def test_the_user_table_says_what_was_given_and_what_was_derived(nominal):
    from wheeliekit.reports.liftoff_pages import user_and_chair

    me = nominal.replace(**{"user.mass": 82.0, "user.stature": 1.83, "user.offset": 0.03})
    rows = user_and_chair(me, given=["user.mass", "user.stature", "user.offset"]).set_index("quantity")
    assert rows.loc["user.mass", "source"] == "given" and rows.loc["user.mass", "value"] == 82.0
    assert rows.loc["user.bmi", "source"] == "derived"
    assert rows.loc["user.bmi", "value"] == pytest.approx(24.49, abs=0.01)
    assert rows.loc["chair.wheel_radius", "source"] == "preset"
    assert "default from BMI" not in " ".join(rows["meaning"])
    by_bmi = user_and_chair(nominal.replace(**{"user.mass": None, "user.bmi": 30.0}), given=["user.bmi"])
    by_bmi = by_bmi.set_index("quantity")
    assert by_bmi.loc["user.mass", "source"] == "derived"
    assert by_bmi.loc["user.mass", "value"] == pytest.approx(30 * 1.75 ** 2)
    assert by_bmi.loc["user.bmi", "source"] == "given"


def test_thesis_tables_in_the_thesis_order_with_units_and_legends():
    from wheeliekit.reports.thesis_tables import legend, thesis_order, with_units

    frame = pd.DataFrame({"controller": ["smc", "pi", "pi", "lqr"], "quantity": ["l3", "l3", "user_mass", "l4"],
                          "mode": ["indoor", "joystick", "freerun", "indoor"], "condition": ["1", "2", "2", "1"]})
    ordered = thesis_order(frame)
    assert list(zip(ordered["controller"], ordered["quantity"])) == [
        ("pi", "user_mass"), ("pi", "l3"), ("lqr", "l4"), ("smc", "l3")]
    assert list(with_units(ordered)["unit"]) == ["kg", "m", "m", "m"]
    headings = [h for h, _ in legend("6.4")]
    assert any("modes" in h for h in headings) and any("conditions of Table 6.4" in h for h in headings)
    conditions = dict(legend("6.4")[1][1].values.tolist())
    assert conditions["1"].startswith("user leaned forward 15°")


def test_a_printed_bound_is_shown_as_printed():
    from wheeliekit.reports.thesis_tables import printed_bounds

    layout = pd.DataFrame({"controller": ["smc", "pi"], "quantity": ["chassis_mass", "chassis_mass"],
                           "indoor-1 printed": [2000.0, 269.0], "joystick-1 printed": [2000.0, 945.0]})
    shown = printed_bounds(layout, "6.4")
    assert list(shown["indoor-1 printed"]) == ["+2000 (more than 2000)", 269.0]
    assert list(shown["joystick-1 printed"]) == ["+2000 (more than 2000)", 945.0]
