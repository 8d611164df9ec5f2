"""The curb command's page: the chair drawn over the curb, titled with the user, saying what holds and
what is not modelled, rendered whole in Chromium."""

import pytest
from conftest import CHROMIUM, CHROMIUM_ARGS, open_clean, page_figures, visible_text

from wheeliekit.cli import main


def test_the_curb_page_draws_the_chair_over_the_curb_and_names_its_verdicts(tmp_path):
    assert main(["liftoff", "--curb-height", "0.1", "--curb-distance", "0.3", "--torque-max", "60", "--mass", "82",
                 "--out", str(tmp_path)]) == 0
    html = (tmp_path / "curb.html").read_text(encoding="utf-8")
    text = visible_text(html)
    assert "Curb ascent, your user: 82 kg, 1.75 m" in text
    for sentence in ("Casters over: their lowest point stays 20 mm above the curb's top",
                     "the paper's balancing law within the motor's bound: balanced at rest",
                     "Rear wheels: with the casters set down on the top they reach the edge at",
                     "do not get up (stall): the whole chair is not on the curb",
                     "pivoting about the edge quasi-statically with the whole weight on the rear wheels needs",
                     "Traction: the ascent needs |F_t|/N up to"):
        assert sentence in text, sentence
    drawn = [f for f in page_figures(html) if "chair" in f["layout"].get("meta", {})]
    assert len(drawn) == 1 and drawn[0]["layout"]["shapes"][0]["y1"] == pytest.approx(0.1)  # the curb's block
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        open_clean(browser, tmp_path / "curb.html", min_charts=3).close()
        browser.close()
