"""The installed program, as a new user runs it: the wheel in a fresh virtual environment, the
README's first command from an empty folder (see the `installed` fixture in conftest.py)."""

import json
import math
import re
from pathlib import Path

import pandas as pd
import pytest

CENSORED = "censored"  # a limit at its search's edge is a bound ('≥ 1.0 (search bound)'), not a value


def test_readme_first_command_writes_the_full_report(installed):
    report = installed.report
    table = pd.read_csv(report / "reproduction.csv", dtype={"seed": str})
    print(f"reproduction rows: published 324, ours {len(table)}, tolerance exact")
    assert len(table) == 324
    assert set(table["seed"]) == {"000", "001"}
    for _, row in table.iterrows():  # every row: a published value and, but for censored cells, ours
        assert math.isfinite(row["published"]), row["quantity"]
        assert math.isfinite(row["reproduced"]) or CENSORED in row["interpretation"], row["quantity"]
        assert row["verdict"] in ("within", "explained", "differs"), row["quantity"]
    index = (report / "index.html").read_text(encoding="utf-8")
    links = re.findall(r'href="([^"#]+\.html)"', index)
    assert len(links) >= 9
    for href in links:
        assert (report / href).exists(), href
    assert (report / "reproduction.parquet").exists() and (report / "reproduction.columns.csv").exists()


@pytest.mark.parametrize("args", [[], ["sweep"], ["simulate"], ["robust"]])
def test_installed_groups_print_help_and_exit_0(installed, tmp_path, args):
    done = installed.run(*args, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Usage: wheeliekit" in done.stdout and "Traceback" not in done.stderr


def test_installed_version_and_studies(installed, tmp_path):
    from importlib.metadata import version

    done = installed.run("--version", cwd=tmp_path)
    assert done.returncode == 0 and done.stdout.strip() == f"wheeliekit {version('wheeliekit')}"
    done = installed.run("studies", "--json", cwd=tmp_path)
    assert done.returncode == 0 and '"table64"' in done.stdout
    for name in ("wheelie_robust_population", "wheelie_sensor_offset", "wheelie_robust_tuning"):  # one K for many users
        assert f'"{name}"' in done.stdout, name
    assert not any(tmp_path.iterdir())  # listing writes nothing


def test_installed_sweep_runs_a_shipped_study_by_name(installed, tmp_path):
    done = installed.run("sweep", "run", "wheelie_grid", "--out", "grid", "--workers", "2", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    results = pd.read_csv(tmp_path / "grid" / "results.csv")
    assert len(results) == 36 and set(results["status"]) == {"done"}


def test_the_readme_liftoff_command_runs_installed(installed, tmp_path):
    """The README's one command-line lift-off, as printed, from the installed wheel."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    line = re.search(r"`wheeliekit (liftoff --mass[^`]*)`", readme.replace("\n", " ")).group(1)
    args = line.split()
    done = installed.run(*args, "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    payload = json.loads(done.stdout)
    assert payload["success"] and payload["peak_torque"] <= 70.0 + 1e-6 and payload["outputs"] == {}
    assert list(tmp_path.iterdir()) == []  # --json without --out writes nothing


def test_installed_measure_identify_and_uncertainty_chain(installed, tmp_path):
    """Your own chair from the installed wheel: the template measured into a params file, a trial
    identified, and the fitting table's verdicts as probabilities from the measured σ."""
    done = installed.run("measure", "--template", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (tmp_path / "m.toml").write_text(done.stdout)
    done = installed.run("measure", "m.toml", "--out", "chair", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["estimates"]["chair.wheel_inertia"]["sigma"] > 0
    done = installed.run("liftoff-torque", "--params", "chair/params.toml", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["uncertainty"]["tau_liftoff"]["sd"] > 0
    from wheeliekit.identify.synthetic import wheelie_trial
    from wheeliekit.params import preset

    wheelie_trial(preset(), duration=3.0, seed=0).to_csv(tmp_path / "trial.csv", index=False)
    done = installed.run("identify", "--log", "trial.csv", "--estimate", "chair.frame_inertia", "--json",
                         cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    low, high = json.loads(done.stdout)["estimates"]["chair.frame_inertia"]["ci95"]
    assert low < 1.67 < high


def test_installed_dynamic_stability_writes_its_table_and_page(installed, tmp_path):
    """The wheelie battery for the nominal user from the installed wheel: its table, column dictionary and
    page, the page drawn whole in Chromium."""
    from conftest import CHROMIUM, CHROMIUM_ARGS, open_clean
    from playwright import sync_api

    done = installed.run("dynamic-stability", "--slopes", "0,10", "--out", "dyn", cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    table = pd.read_csv(tmp_path / "dyn" / "dynamic_stability.csv")
    manoeuvres = {"start", "stop_forward", "stop_reverse", "step_down_5cm", "step_down_10cm", "block"}
    print(f"rows: expected 2 controllers × 6 manoeuvres × 2 slopes = 24, ours {len(table)}")
    assert len(table) == 24 and set(table["manoeuvre"]) == manoeuvres and table["score"].between(0, 3).all()
    assert (tmp_path / "dyn" / "dynamic_stability.columns.csv").exists()
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        open_clean(browser, tmp_path / "dyn" / "dynamic_stability.html", min_charts=4).close()
        browser.close()


def test_installed_downhill_block_study_maps_its_four_outcomes(installed, tmp_path):
    """A small downhill-block study from the installed wheel meets the four outcomes and maps them."""
    from conftest import CHROMIUM, CHROMIUM_ARGS, open_clean
    from playwright import sync_api

    (tmp_path / "block.toml").write_text(
        '[study]\nname = "block"\nplant = "wheelie"\ntask = "downhill-block"\ncontrollers = ["none"]\n'
        'base = { "slope_deg" = 0.0 }\n[[axes]]\nname = "speed"\nvalues = [0.5, 5.5]\n'
        '[[axes]]\nname = "block_height"\nvalues = [0.01, 0.04]\n'
        '[[axes]]\nname = "user.offset"\nvalues = [-0.05, 0.10]\n')
    done = installed.run("sweep", "run", "block.toml", "--out", "block", "--workers", "2", cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    results = pd.read_csv(tmp_path / "block" / "results.csv")
    assert set(results["outcome"]) == {"forward tip", "backward tip", "rolled over", "stopped"}
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = open_clean(browser, tmp_path / "block" / "results.html", min_charts=1)
        assert page.get_by_text("(outcome map)").first.is_visible()
        browser.close()
