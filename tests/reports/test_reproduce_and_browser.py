"""`wheeliekit reproduce` end to end (the installed program), and every page it writes loaded in
headless Chromium."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import CHROMIUM, CHROMIUM_ARGS, open_clean  # noqa: E402 — the tests' Chromium, shared


@pytest.fixture(scope="module")
def report(installed):
    """The report the installed program wrote from the README's first command (conftest.py)."""
    return installed.report


def test_reproduction_table_covers_both_seeds(report):
    table = pd.read_csv(report / "reproduction.csv", dtype={"seed": str})
    assert list(table.columns) == ["quantity", "seed", "where", "published", "published_kind", "reproduced",
                                   "unit", "rel_diff", "tolerance", "verdict", "explanation", "interpretation"]
    assert set(table["seed"]) == {"000", "001"}
    needed = ["J", "peak_torque", "tau_liftoff", "accel_liftoff", "closed-loop J with the paper's K",
              "tuned J / open-loop J", "open-loop pole"]
    for q in needed:
        assert (table["quantity"] == q).any(), q
    for prefix in ("LQR K", "LQR closed-loop poles", "A_d", "SMC surface", "Table 6.1", "Table 6.4"):
        assert table["quantity"].str.startswith(prefix).any(), prefix
    computed = table["reproduced"].notna()
    # the only empty cells are censored limits (a search bound, not a value; see README)
    assert table.loc[~computed, "interpretation"].str.contains("censored").all()
    assert (table.loc[table["seed"] == "000", "rel_diff"].abs() < 0.25).all()
    assert (report / "reproduction.parquet").exists() and (report / "reproduction.columns.csv").exists()


RECORDED = Path(__file__).parent / "data" / "reproduction_recorded.csv"


def test_reproduction_table_equals_the_recorded_one(report):
    """Every row of reproduction.csv — the quantity, its value (1e-6 relative; 1e-12 absolute near 0)
    and its verdict — equals the table recorded from the released program (data/), so that a change
    of the code's structure cannot move a published comparison unseen."""
    keys = ["quantity", "seed", "where", "published"]  # unique: the four open-loop poles share a where
    ours = pd.read_csv(report / "reproduction.csv", dtype={"seed": str}).set_index(keys)
    recorded = pd.read_csv(RECORDED, dtype={"seed": str}).set_index(keys)
    assert ours.index.is_unique and sorted(ours.index) == sorted(recorded.index)
    ours = ours.loc[recorded.index]
    assert (ours["verdict"] == recorded["verdict"]).all(), ours.index[ours["verdict"] != recorded["verdict"]].tolist()
    both = ours["reproduced"].notna() & recorded["reproduced"].notna()
    assert (ours["reproduced"].notna() == recorded["reproduced"].notna()).all()
    a, b = ours.loc[both, "reproduced"].to_numpy(), recorded.loc[both, "reproduced"].to_numpy()
    moved = np.abs(a - b) > 1e-6 * np.abs(b) + 1e-12
    assert not moved.any(), list(zip(ours.index[both][moved], a[moved], b[moved]))


def _pages(report):
    return sorted(report.rglob("*.html"))


def test_every_page_renders_offline_in_chromium(report):
    sync_api = pytest.importorskip("playwright.sync_api")
    pages = _pages(report)
    assert len(pages) >= 9
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for path in pages:
            open_clean(browser, path).close()
        browser.close()


def test_sorting_a_table_in_the_browser(report):
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page()
        page.goto((report / "index.html").as_uri(), wait_until="load")
        header = page.locator("table").first.locator("th").nth(4)  # "reproduced"
        header.click()
        cells = page.locator("table").first.locator("tbody tr td:nth-child(5)")
        values = [float(v) for v in cells.evaluate_all("els => els.map(e => e.dataset.v)") if v not in ("", None)]
        assert values == sorted(values)
        browser.close()


def test_every_row_is_judged_by_its_kind_and_the_tests_tolerance(report):
    from wheeliekit.reports.verdicts import KINDS, TOLERANCES, VERDICTS

    table = pd.read_csv(report / "reproduction.csv", dtype={"seed": str}, keep_default_na=False,
                        na_values={"reproduced": [""], "rel_diff": [""], "published": [""]})
    assert set(table["published_kind"]) <= set(KINDS) and set(table["verdict"]) <= set(VERDICTS)
    assert (table["tolerance"] != "").all()
    for _, r in table[table["seed"] == "000"].iterrows():  # recomputed here from the values
        tol = TOLERANCES.get(r["quantity"])
        if tol is None:
            assert r["verdict"] == "explained" and r["explanation"], r["quantity"]
            continue
        assert r["tolerance"] == tol.text(r["unit"]), r["quantity"]
        ok = tol.holds(r["published"], r["reproduced"], r["published_kind"])
        assert r["verdict"] == ("within" if ok else ("explained" if r["explanation"] else "differs")), r["quantity"]
    kind = table.set_index("quantity")["published_kind"]
    assert kind["rise_time"] == "upper-bound" and kind["peak_torque"] == "approximate"
    assert kind["tuned J / open-loop J"] == "derived"
    assert kind["Table 6.4 smc chassis_mass [joystick-1]"] == "lower-bound"  # printed '+2000'
    assert kind["Table 6.4 smc chassis_mass [indoor-1]"] == "lower-bound"
    assert (table.loc[table["verdict"] == "explained", "explanation"] != "").all()
    calibrated = ["J", "closed-loop J with the paper's K", "tuned J / open-loop J", "tuned K1", "tuned K2",
                  "tuned K3", "open-loop pole"]
    for q in calibrated:
        assert table.loc[table["quantity"] == q, "interpretation"].str.contains("calibrated").all(), q
    assert table.loc[table["quantity"].str.startswith("Table 6."), "interpretation"].str.contains("calibrated").all()


def test_every_row_computed_on_a_calibrated_preset_or_plant_says_calibrated(report):
    """Each row's interpretation opens with the preset or plant it was computed on; 'calibrated'
    appears exactly when that preset or plant is calibrated (reports.reproduce.calibrated)."""
    import re

    from wheeliekit.reports.reproduce import PLANT_DESCRIPTIONS, calibrated

    table = pd.read_csv(report / "reproduction.csv", dtype={"seed": str}, keep_default_na=False)
    names = sorted(PLANT_DESCRIPTIONS, key=len, reverse=True)  # 'derived-fit' before 'derived'
    opening = re.compile(r"^(" + "|".join(map(re.escape, names)) + r") \(")
    used = {}
    for _, r in table.iterrows():
        found = opening.match(r["interpretation"])
        assert found, f"{r['quantity']}: no preset or plant named first in {r['interpretation']!r}"
        plant = used[r["quantity"]] = found.group(1)
        says = re.search(r"\bcalibrated\b", r["interpretation"]) is not None
        assert says is calibrated(plant), f"{r['quantity']} on {plant}: {r['interpretation']!r}"
    for q in ("J", "closed-loop J with the paper's K", "tuned J / open-loop J", "tuned K1", "tuned K2", "tuned K3"):
        assert used[q] == "agile2009-nominal", q
    assert used["J (literal reconstruction)"] == "agile2009-literal"
    assert used["open-loop pole"] == "derived-fit"
    assert {used[q] for q in used if q.startswith("Table 6.")} == {"derived-fit"}
    assert {used[q] for q in used if q.startswith("LQR K")} == {"thesis-linear"}


def _browser(sync_api, pw):
    return pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)


def _cells(page, table):
    return page.locator(table).locator("tbody tr").evaluate_all(
        "rows => rows.map(r => Array.from(r.cells).map(c => c.textContent))")


def test_index_opens_with_a_summary_that_counts_the_table(report):
    sync_api = pytest.importorskip("playwright.sync_api")
    table = pd.read_csv(report / "reproduction.csv", dtype={"seed": str})
    with sync_api.sync_playwright() as pw:
        browser = _browser(sync_api, pw)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.goto((report / "index.html").as_uri(), wait_until="load")
        headings = page.locator("h2").all_text_contents()
        assert headings[0] == "The pages of this report" and headings[1].startswith("Summary")
        full = headings.index("Reproduction table (grouped by seed and section)")
        assert full > headings.index("The five largest differences") > 1
        links = page.locator("nav.top a")
        assert links.count() >= 10
        link_top = links.first.bounding_box()["y"]
        assert link_top < 900  # the links are on the first screen (they sat ~14,000 px down)
        summary = _cells(page, "table >> nth=0")
        total = summary[-1]
        assert total[0] == "all" and int(total[2]) == len(table)
        for k, v in enumerate(("within", "explained", "differs")):
            assert int(total[3 + k]) == (table["verdict"] == v).sum()
        rows = page.locator("table >> nth=2").locator("tbody tr")
        assert rows.count() == len(table)
        offered = page.locator("select[data-filter-table] option").all_inner_texts()
        for verdict in ("within", "explained", "differs"):  # the filter offers the verdicts the table has
            assert (verdict in offered) == bool((table["verdict"] == verdict).any()), (verdict, offered)
        page.select_option("select[data-filter-table]", "explained")
        visible = rows.evaluate_all("rs => rs.filter(r => !r.hidden).length")
        assert visible == (table["verdict"] == "explained").sum() > 0
        browser.close()


def test_pages_fit_a_1280_px_window_and_show_no_placeholder_units(report):
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        browser = _browser(sync_api, pw)
        for path in _pages(report):
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.goto(path.as_uri(), wait_until="load")
            page.wait_for_timeout(200)
            width = page.evaluate("document.documentElement.scrollWidth")
            assert width <= 1280, f"{path.relative_to(report)}: {width} px wide"
            headers = page.locator("th").all_text_contents()
            bad = [h for h in headers if "[(" in h or "[-]" in h or h.endswith("[]")]
            assert not bad, f"{path.relative_to(report)}: {bad[:3]}"
            page.close()
        browser.close()


def test_report_folder_shares_one_plotly_and_stays_small(report):
    plotly_copies = list(report.rglob("plotly*.js"))
    assert [p.relative_to(report).as_posix() for p in plotly_copies] == ["assets/plotly.min.js"]
    size = sum(p.stat().st_size for p in report.rglob("*") if p.is_file())
    assert size <= 15_000_000, f"{size / 1e6:.1f} MB"
    for path in _pages(report):
        html = path.read_text(encoding="utf-8")
        assert ("plotly.min.js" in html) == ('data-chart="plotly"' in html), path
        assert "function(" not in html.split("</head>")[0] or "plotly.min.js" in html


def test_the_lift_off_animation_advances_when_played(report):
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        browser = _browser(sync_api, pw)
        for page_path in ("liftoff/liftoff.html", "wheelie/wheelie.html"):
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.goto((report / page_path).as_uri(), wait_until="load")
            chart = page.locator("figure div[data-chart=plotly]").first
            chart.wait_for()
            assert page.locator("figure").first.locator("figcaption").text_content().count("Fig.") >= 1
            controls = page.locator("figure .chair-controls").first
            controls.wait_for()
            probe = ("el => [+el.parentNode.querySelector('.chair-controls input').value, "
                     "el.querySelectorAll('.scatterlayer .trace')[1].querySelector('path.js-line')"
                     ".getAttribute('d')]")  # the time slider and the drawn wheel
            page.wait_for_function("() => document.querySelector('.chair-controls span').textContent.trim()")
            before = chart.evaluate(probe)  # the first instant, drawn once the axes span the chair
            controls.locator("button", has_text="play").click()
            page.wait_for_timeout(1500)
            after = chart.evaluate(probe)
            assert after[0] > before[0] and after[1] != before[1], (page_path, before, after)
            # dragging the slider back draws the first instant again (compared at one layout: the figure
            # may be resized by its responsive layout once after load, which moves every drawn path)
            controls.locator("input").fill("0")
            first = chart.evaluate(probe)
            controls.locator("input").fill(str(after[0]))
            assert chart.evaluate(probe) != first
            controls.locator("input").fill("0")
            assert first[0] == 0 and chart.evaluate(probe) == first
            page.close()
        browser.close()


def test_a_two_axis_sweep_draws_a_heat_map(tmp_path):
    import itertools

    import numpy as np

    from wheeliekit.reports.sweep_pages import sweep_page
    from wheeliekit.sweeps.shipped import load_shipped

    sync_api = pytest.importorskip("playwright.sync_api")
    spec = load_shipped("quick")
    frame = pd.DataFrame([{"point": i, "status": "done", "controller": "lqr", "mode": "joystick", "m4": m,
                           "l4": l, "stable": bool(m * l < 60), "max_abs_theta3": 0.1 * m * l}
                          for i, (m, l) in enumerate(itertools.product(np.linspace(50, 190, 15),
                                                                       np.linspace(0.2, 0.72, 14)))])
    summary = pd.DataFrame([{"metric": "stable", "share": float(frame["stable"].mean())}])
    sweep_page(spec, frame, summary, {}).write(tmp_path / "results.html")
    with sync_api.sync_playwright() as pw:
        browser = _browser(sync_api, pw)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        errors = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.goto((tmp_path / "results.html").as_uri(), wait_until="load")
        chart = page.locator("div[data-chart=plotly]").first
        chart.wait_for()
        assert chart.evaluate("el => el.data[0].type") == "heatmap"
        assert chart.evaluate("el => el._fullData[0].z.length") == 14  # l4 rows × m4 columns
        assert chart.evaluate("el => el._fullData[0].z[0].length") == 15
        assert chart.locator(".hm image").count() > 0  # drawn
        assert not errors
        browser.close()
