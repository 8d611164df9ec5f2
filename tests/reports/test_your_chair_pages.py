"""The pages of your own chair — measurements, identification, and the fitting table with
probabilities — open in headless Chromium with every chart drawn, every table filled, no console
error and no request off the file system."""

import tomllib

import pytest

from conftest import CHROMIUM, CHROMIUM_ARGS, open_clean  # noqa: E402 — the tests' Chromium, shared
from wheeliekit.cli import main
from wheeliekit.identify.synthetic import wheelie_trial


@pytest.fixture(scope="module")
def pages(tmp_path_factory, nominal):
    root = tmp_path_factory.mktemp("chair")
    template = root / "m.toml"
    from wheeliekit.measure.chair import template as measurement_template

    template.write_text(measurement_template())
    assert "inertia" in tomllib.loads(template.read_text())
    assert main(["measure", str(template), "--out", str(root / "measure")]) == 0
    wheelie_trial(nominal, duration=3.0, seed=4).to_csv(root / "trial.csv", index=False)
    assert main(["identify", "--log", str(root / "trial.csv"), "--estimate", "chair.frame_inertia,user.offset",
                 "--out", str(root / "identify")]) == 0
    assert main(["fitting", "--params", str(root / "measure" / "params.toml"), "--offsets", "-0.02:0.06:5",
                 "--out", str(root / "fitting")]) == 0
    return [root / "measure" / "measure.html", root / "identify" / "identify.html", root / "fitting" / "fitting.html"]


def test_the_pages_of_your_own_chair_render_offline(pages):
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for path in pages:
            page = open_clean(browser, path, min_charts=2)
            if path.name == "fitting.html":  # the measured σ made the verdicts probabilities
                assert "Probability that τ_nf is within the motor's limit" in page.content()
            page.close()
        browser.close()
