"""The downhill-block study: a small grid that meets each of the four outcomes, its summary of counts
and its page's outcome map, drawn in Chromium with one legend entry per outcome."""

import pandas as pd
import pytest
from conftest import CHROMIUM, CHROMIUM_ARGS, open_clean

from wheeliekit.reports.sweep_pages import export_study
from wheeliekit.sweeps import load_spec, run_study
from wheeliekit.sweeps.shipped import shipped_names

SMALL = """
[study]
name = "block-small"
plant = "wheelie"
task = "downhill-block"
controllers = ["none"]
base = { "slope_deg" = 0.0 }
[[axes]]
name = "speed"
values = [0.5, 5.5]
[[axes]]
name = "block_height"
values = [0.01, 0.04]
[[axes]]
name = "user.offset"
values = [-0.05, 0.10]
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("block")
    (tmp / "small.toml").write_text(SMALL)
    out = tmp / "out"
    run_study(load_spec(tmp / "small.toml"), out, workers=1)
    export_study(out)
    return out


def test_the_grid_meets_every_outcome(study):
    frame = pd.read_csv(study / "results.csv")
    assert (frame["status"] == "done").all()
    assert set(frame["outcome"]) == {"forward tip", "backward tip", "rolled over", "stopped"}
    summary = pd.read_csv(study / "summary.csv")
    assert list(summary["user.offset"]) == [-0.05, 0.10]
    counts = summary[["forward tip", "backward tip", "rolled over", "stopped", "undecided"]].sum(axis=1)
    assert list(counts) == list(summary["points"]) == [4, 4]
    columns = pd.read_csv(study / "results.columns.csv").set_index("name")
    assert columns.at["block_height", "unit"] == "m" and "tipping pitch" in columns.at["outcome", "meaning"]


def test_the_page_maps_the_outcome(study):
    from playwright import sync_api
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = open_clean(browser, study / "results.html", min_charts=1)
        assert page.get_by_text("outcome over speed × block_height (outcome map)").first.is_visible()
        legend = page.locator(".legendtext").evaluate_all("els => els.map(e => e.textContent)")
        assert {"forward tip", "backward tip", "rolled over", "stopped"} <= set(legend)
        assert page.locator(".heatmaplayer").count() >= 1
        browser.close()


def test_the_study_is_shipped():
    assert "downhill_block" in shipped_names()
