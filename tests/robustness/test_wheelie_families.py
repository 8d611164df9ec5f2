import json

import pytest

from wheeliekit.cli import main
from wheeliekit.control.wheelie import paper_gains
from wheeliekit.robustness.wheelie_families import family_cases, run_cases, study_cases
from wheeliekit.sim import seed000_scenario


@pytest.fixture(scope="module")
def families(nominal):
    return run_cases(family_cases(nominal, "all"), paper_gains(), seed000_scenario())


def test_every_family_member_is_stable_with_the_papers_gains(families):
    s = families.summary
    print(s[["family", "value", "stable", "reason", "J_rise", "peak_torque"]].to_string())
    assert len(s) == 3 + 3 + 4 and s["nominal"].sum() == 3
    assert s["stable"].all(), s.loc[~s["stable"], ["family", "value", "reason"]]


def test_family_trends_like_the_paper(families):
    s = families.summary.set_index(["family", "value"])
    # Fig. 7: the offset dominates the lift-off effort; Figs. 5–6: mass and stature matter less.
    assert s.loc[("offset", "0.1"), "J_rise"] > 3 * s.loc[("offset", "0.0"), "J_rise"]
    assert s.loc[("mass", "90.0"), "J_rise"] > s.loc[("mass", "60.0"), "J_rise"]
    # the push barely matters to any of them (paper §6)
    assert (families.summary["peak_phi_after_push"] < 0.01).all()
    # the reference step is reached within about 3–4 s (paper: "about 3 seconds")
    assert families.summary["settle_speed_s"].dropna().between(2.0, 5.0).all()


def test_unknown_family_is_refused(nominal):
    from wheeliekit.errors import UnknownNameError
    with pytest.raises(UnknownNameError, match="unknown family 'height'"):
        study_cases(nominal, "height")


def test_grid_from_the_cli_names_the_hardest_combinations(tmp_path, capsys):
    code = main(["simulate", "wheelie", "--scenario", "seed000", "--grid", "--json",
                 "--out", str(tmp_path)])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0
    cases = payload["cases"]
    assert len(cases) == 3 * 3 * 4
    assert {"family", "value", "nominal", "stable", "J_rise", "peak_torque"} <= cases[0].keys()
    hardest = max(cases, key=lambda c: c["peak_torque"])
    assert hardest["offset"] == 0.10  # the largest offset needs the largest torque
    assert (tmp_path / "summary.csv").exists() and (tmp_path / "wheelie.html").exists()
    print("hardest:", hardest["value"], hardest["peak_torque"], hardest["stable"], hardest["reason"])
