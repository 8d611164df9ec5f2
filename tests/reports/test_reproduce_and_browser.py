"""`wheeliekit reproduce` end to end (the installed program), and every page it writes loaded in
headless Chromium."""

import shutil

import pandas as pd
import pytest

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def report(installed):
    """The report the installed program wrote from the README's first command (conftest.py)."""
    return installed.report


def test_reproduction_table_covers_both_seeds(report):
    table = pd.read_csv(report / "reproduction.csv", dtype={"seed": str})
    assert list(table.columns) == ["quantity", "seed", "where", "published", "reproduced", "unit",
                                   "rel_diff", "interpretation"]
    assert set(table["seed"]) == {"000", "001"}
    needed = ["J", "peak_torque", "tau_liftoff", "accel_liftoff", "closed-loop J with the paper's K",
              "tuned J / open-loop J", "open-loop pole"]
    for q in needed:
        assert (table["quantity"] == q).any(), q
    for prefix in ("LQR K", "LQR closed-loop poles", "A_d", "SMC surface", "Table 6.1", "Table 6.4"):
        assert table["quantity"].str.startswith(prefix).any(), prefix
    computed = table["reproduced"].notna()
    # the only empty cells are table cells unstable at nominal (Table 6.4 Indoor-1, see README)
    assert table.loc[~computed, "quantity"].str.contains("indoor-1").all()
    assert (table.loc[table["seed"] == "000", "rel_diff"].abs() < 0.25).all()
    assert (report / "reproduction.parquet").exists() and (report / "reproduction.columns.csv").exists()


def _pages(report):
    return sorted(report.rglob("*.html"))


def test_every_page_renders_offline_in_chromium(report):
    sync_api = pytest.importorskip("playwright.sync_api")
    pages = _pages(report)
    assert len(pages) >= 9
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for path in pages:
            page = browser.new_page()
            errors, requests = [], []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda r: requests.append(r.url)
                    if not r.url.startswith(("file:", "data:", "about:", "blob:")) else None)
            page.goto(path.as_uri(), wait_until="load")
            page.wait_for_timeout(300)
            charts = page.locator("div[data-chart=plotly]")
            for k in range(charts.count()):
                assert charts.nth(k).locator(".main-svg").count() > 0, f"{path.name}: chart {k} not drawn"
            tables = page.locator("table")
            for k in range(tables.count()):
                assert tables.nth(k).locator("tbody tr").count() > 0, f"{path.name}: table {k} empty"
            assert not errors, f"{path.name}: console errors {errors[:3]}"
            assert not requests, f"{path.name}: network requests {requests[:3]}"
            page.close()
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
