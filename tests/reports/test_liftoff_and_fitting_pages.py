"""The lift-off and fitting pages in headless Chromium: a screenshot that is not blank, and the texts a
reader needs visible — who was solved for, τ_nf's headroom and the travel in metres on the lift-off page;
what ends each range, the recommended offset and the metre axis on the fitting page."""

import pytest

from conftest import CHROMIUM, CHROMIUM_ARGS, open_watched  # noqa: E402 — the tests' Chromium, shared
from wheeliekit.cli import main


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    root = tmp_path_factory.mktemp("pages")
    users = root / "clinic.csv"
    users.write_text("name,stature,mass\nClient,1.83,82\n")
    assert main(["liftoff", "--mass", "82", "--stature", "1.83", "--offset", "0.03", "--torque-max", "70",
                 "--nodes", "40", "--out", str(root / "liftoff")]) == 0
    assert main(["fitting", "--users", str(users), "--offsets", "-0.02:0.06:5", "--no-curbs",
                 "--out", str(root / "fitting")]) == 0
    return root / "liftoff" / "liftoff.html", root / "fitting" / "fitting.html"


def _visible(page, text: str) -> bool:
    return page.get_by_text(text, exact=False).first.is_visible()


def test_the_new_fields_are_visible_on_the_rendered_pages(pages):
    sync_api = pytest.importorskip("playwright.sync_api")
    liftoff, fitting = pages
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page, errors, requests = open_watched(browser, liftoff)
        page.wait_for_timeout(300)
        shot = page.screenshot(full_page=True)
        assert len(shot) > 20_000  # a drawn page, not a blank one
        for text in ("82 kg, 1.83 m, shoulder–axle offset +0.03 m", "τ_nf headroom 7.7 N·m",
                     "travel 2.9", "Bounds, lift-off torque and travel", "torque_headroom", "travel_m",
                     "time_at_torque_bound_s", "derived"):
            assert _visible(page, text), text
        assert not errors and not requests, (errors[:3], requests[:3])
        page.close()
        page, errors, requests = open_watched(browser, fitting)
        page.wait_for_timeout(300)
        assert len(page.screenshot(full_page=True)) > 20_000
        for text in ("limited below by the grid's edge", "recommended offset", "limit_low_by", "low_at_grid_edge",
                     "recommended_offset", "Client: 1.83 m / 82 kg (BMI 24)"):
            assert _visible(page, text), text
        axis = page.locator("div[data-chart=plotly] .xtitle").first
        assert axis.is_visible() and axis.text_content().startswith("shoulder–axle offset [m]")
        assert page.locator("text=[cm]").count() == 0
        assert not errors and not requests, (errors[:3], requests[:3])
        page.close()
        browser.close()


def test_the_fitting_row_table_is_readable_in_a_1280_px_window(pages):
    """Every key column of the every-row table is in view without scrolling sideways, and no header or
    user label wraps: each row is one line high (the full table is fitting.csv)."""
    sync_api = pytest.importorskip("playwright.sync_api")
    _, fitting = pages
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.goto(fitting.as_uri(), wait_until="load")
        table = page.locator("table.one-line").last
        sizes = table.evaluate("""t => ({table: t.getBoundingClientRect().width,
            box: t.parentElement.clientWidth, window: window.innerWidth,
            headers: [...t.querySelectorAll('th')].map(h => h.textContent),
            heights: [...t.querySelectorAll('th, tbody tr')].map(e => e.getBoundingClientRect().height),
            line: parseFloat(getComputedStyle(t.querySelector('td')).lineHeight) || 20})""")
        print(sizes["headers"], f"table {sizes['table']:.0f} px in a {sizes['box']} px box")
        assert sizes["headers"][:4] == ["user", "offset [m]", "ok", "fails"]
        assert sizes["table"] <= sizes["box"] <= sizes["window"]
        assert max(sizes["heights"]) < 2 * sizes["line"], max(sizes["heights"])
        browser.close()
