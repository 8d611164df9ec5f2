"""The self-balancing chair's start-and-stop battery on slopes (robustness.dynamic_balance): it covers every
controller × mode × slope, scores the thesis's LQR in Joystick 3 on level ground, never scores a slope better
than level ground, scores a weakened law 0, puts each score threshold at its stated edge; the command writes its
files and refuses bad slopes; the page renders whole in Chromium."""

import itertools
import json
import math
from dataclasses import replace

import numpy as np
import pytest
from conftest import CHROMIUM, CHROMIUM_ARGS, open_clean, page_figures, visible_text

from wheeliekit import reference_seed001 as printed
from wheeliekit.cli import main
from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.models.balance import W_NAMES, to_vector, wheel_loads
from wheeliekit.robustness import dynamic_balance as db
from wheeliekit.robustness.dynamic_balance import (BALANCE_BATTERY_COLUMNS, PITCH_BAND, REST_RATE, REST_SPEED,
                                                   SATURATION_HOLD_S, RunMeasures, battery_row, run_battery, score)

PARAMS = plant_params("derived")


def test_the_battery_covers_every_controller_mode_and_slope(monkeypatch):
    """Each of the 4 controllers × 3 modes × 4 default slopes gets one row (the runs stubbed: this checks the
    loop and the designs, not the physics)."""
    seen = []

    def fake_row(params, law, mode, slope, command=None, options=None, name=None):
        seen.append((name, mode, slope, law.mode.name))
        return {**dict.fromkeys(BALANCE_BATTERY_COLUMNS, 0.0), "controller": name, "mode": mode,
                "slope_deg": slope, "score": 3, "reason": "stub"}, None

    monkeypatch.setattr(db, "battery_row", fake_row)
    monkeypatch.setattr(db, "command_lean", lambda *a, **k: 0.05)
    table = run_battery().table
    expected = set(itertools.product(db.CONTROLLERS, db.MODES, db.SLOPES_DEG))
    assert set(zip(table["controller"], table["mode"], table["slope_deg"])) == expected
    assert len(table) == len(expected) == 4 * 3 * 4
    assert all(mode == law_mode for _, mode, _, law_mode in seen)  # each mode's own design
    assert set(db.CONTROLLERS) == {"pi", "lqr", "smc", "robust"} and db.SLOPES_DEG == (0.0, 3.0, 6.0, 10.0)
    assert list(table.columns) == list(BALANCE_BATTERY_COLUMNS)


def test_full_speed_is_the_thesis_v_max():
    # expected: v_max = 0.5 m/s (seed 001 §6.1); ours: FULL_SPEED; tolerance: exact
    assert db.FULL_SPEED == printed.SIM_LIMITS_SEC_6_1["value"]["v_max"]


def test_the_wheels_carry_the_weight_at_rest_and_less_while_the_chassis_swings():
    """At rest on level ground each wheel carries half the weight: expected Σm·g/2 = 129 kg × 9.8 m/s² / 2 =
    632.1 N, ours wheel_loads, tolerance 1e-9 N. Swinging at θ̇3 = 1 rad/s upright, the centripetal
    acceleration of the chassis and user lightens the ground by (m3·l3 + m4·(l3 + l4))·θ̇3² = 53 N."""
    p, w = to_vector(PARAMS), np.zeros(len(W_NAMES))
    N, n_min = (float(v) for v in wheel_loads()(np.zeros(4), 0.0, p, w))
    weight = (PARAMS.m1 + PARAMS.m2 + PARAMS.m3 + PARAMS.m4) * PARAMS.g
    assert N == pytest.approx(weight, abs=1e-9) and n_min == pytest.approx(weight / 2, abs=1e-9)
    N_swing, _ = (float(v) for v in wheel_loads()(np.array([0.0, 0.0, 1.0, 0.0]), 0.0, p, w))
    lift = PARAMS.m3 * PARAMS.l3 + PARAMS.m4 * (PARAMS.l3 + PARAMS.l4)
    assert weight - N_swing == pytest.approx(lift, abs=1e-9)
    w[W_NAMES.index("beta")] = math.radians(10)  # on a slope the normal load is the weight's normal component
    N_slope, _ = (float(v) for v in wheel_loads()(np.zeros(4), 0.0, p, w))
    assert N_slope == pytest.approx(weight * math.cos(math.radians(10)), abs=1e-9)


def test_lqr_in_joystick_on_level_ground_scores_3():
    """The thesis's LQR in Joystick, v_ref 0 → 0.5 m/s → 0 on level ground: no lift (score 3), peak pitch inside
    the 0.1 rad band, positive normal forces, below 24 V, back at rest; full speed reached (expected 0.5 m/s,
    tolerance 0.01 m/s)."""
    row, run = battery_row(PARAMS, design_balance("lqr", "joystick"), "joystick", 0.0)
    assert row["score"] == 3, row["reason"]
    assert row["peak_pitch_rad"] < PITCH_BAND and row["min_normal_force_N"] > 0 and row["peak_voltage_V"] < 24
    assert row["speed_before_stop_m_s"] == pytest.approx(0.5, abs=0.01)
    assert abs(row["end_speed_m_s"]) <= REST_SPEED
    assert row["reason"].startswith("held: peak pitch")
    assert row["pitch_margin"] == pytest.approx(1 - row["peak_pitch_rad"] / 0.5)


def test_a_steeper_slope_never_scores_better_than_level_ground():
    """LQR and SMC in Joystick and Indoor, level against 3° and 6°: each slope's score ≤ the level one's (in the
    measured default battery every controller × mode row is non-increasing from 0°; this subset keeps the test
    short). Indoor has no speed integrator, so on a slope it creeps downhill: not at rest, score 1."""
    table = run_battery(("lqr", "smc"), ("joystick", "indoor"), (0.0, 3.0, 6.0), PARAMS).table
    for (c, m), rows in table.groupby(["controller", "mode"]):
        level = int(rows.loc[rows["slope_deg"] == 0.0, "score"].iloc[0])
        for s in rows.itertuples():
            assert s.score <= level, (c, m, s.slope_deg, s.reason)
    indoor = table[(table["mode"] == "indoor") & (table["slope_deg"] == 3.0)]
    assert (indoor["score"] == 1).all() and indoor["reason"].str.contains("not at rest").all()


def test_a_weakened_law_falls_and_scores_0_and_a_steep_slope_tips_the_chair():
    """The LQR with its gains scaled to 0.2 cannot hold the start: it falls (score 0, the fall in the reason); at
    0.3 it recovers with a transient excursion (score 2): the score grades, it is not always 3. A 25° slope tips
    even the full LQR before the command (the motors cannot hold it)."""
    law = design_balance("lqr", "joystick")
    weak, _ = battery_row(PARAMS, replace(law, K=0.2 * law.K, Ki=0.2 * law.Ki), "joystick", 0.0)
    assert weak["score"] == 0 and weak["reason"].startswith("fell at") and weak["pitch_margin"] == 0.0
    softer, _ = battery_row(PARAMS, replace(law, K=0.3 * law.K, Ki=0.3 * law.Ki), "joystick", 0.0)
    assert softer["score"] == 2, softer["reason"]
    steep, _ = battery_row(PARAMS, law, "joystick", 25.0)
    assert steep["score"] == 0 and "before the start command" in steep["reason"]


def _m(**kw):
    base = dict(fell=False, fall_pitch=0.5, peak_pitch=0.05, end_pitch=0.0, end_speed=0.0, end_rate=0.0,
                min_normal=600.0, peak_voltage=12.0, u_max=24.0, saturated=0.0)
    return RunMeasures(**{**base, **kw})


@pytest.mark.parametrize("measures, expected", [
    (_m(), 3),
    (_m(peak_pitch=PITCH_BAND), 3), (_m(peak_pitch=PITCH_BAND + 1e-9), 2),  # the band's edge
    (_m(saturated=0.01), 2), (_m(saturated=SATURATION_HOLD_S), 2), (_m(saturated=SATURATION_HOLD_S + 1e-9), 1),
    (_m(min_normal=1e-9), 3), (_m(min_normal=0.0), 2),  # a wheel unloaded
    (_m(min_normal=float("nan")), 3),  # unknown normal force: pitch alone
    (_m(end_pitch=PITCH_BAND), 3), (_m(end_pitch=-PITCH_BAND - 1e-9, peak_pitch=0.2), 1),
    (_m(end_speed=REST_SPEED), 3), (_m(end_speed=-REST_SPEED - 1e-9), 1),
    (_m(end_rate=REST_RATE), 3), (_m(end_rate=REST_RATE + 1e-9), 1),
    (_m(fell=True, peak_pitch=0.5, end_time=5.0), 0), (_m(failure="non-finite state"), 0),
])
def test_each_score_threshold_sits_at_its_stated_edge(measures, expected):
    s, reason = score(measures)
    assert s == expected, reason
    assert reason


def test_the_score_definition_names_every_value_and_its_thresholds():
    meaning = BALANCE_BATTERY_COLUMNS["score"][1]
    for text in ("3: no lift", "2: a transient lift", "1: a lift that persists", "0: a tip", f"{PITCH_BAND} rad",
                 f"{SATURATION_HOLD_S} s", f"{REST_SPEED} m/s", "no anti-tip stops"):
        assert text in meaning, text
    assert all(unit and what for unit, what in BALANCE_BATTERY_COLUMNS.values())


def _refused(capsys, out, *args):
    code = main(["dynamic-balance", *args, "--out", str(out)])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, (args, err)
    assert len(lines) == 1 and lines[0].startswith("wheeliekit: error:"), (args, err)
    assert not out.exists(), args
    return lines[0]


def test_the_command_refuses_bad_input_in_one_line_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "never"
    assert "'x' is not a number" in _refused(capsys, out, "--slopes", "0,x")
    assert "nan is not allowed" in _refused(capsys, out, "--slopes", "nan")
    assert "45 is not allowed" in _refused(capsys, out, "--slopes", "0,45")
    assert "twice" in _refused(capsys, out, "--slopes", "3,3")
    assert "'dsmc' is not allowed" in _refused(capsys, out, "--controllers", "lqr,dsmc")
    assert "'walk' is not allowed" in _refused(capsys, out, "--modes", "walk")
    assert list(tmp_path.iterdir()) == []


def test_the_command_writes_its_table_and_a_page_that_opens_clean_in_chromium(tmp_path, capsys):
    out = tmp_path / "db"
    assert main(["dynamic-balance", "--controllers", "lqr", "--modes", "joystick", "--slopes", "0,6",
                 "--out", str(out), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert [r["score"] for r in payload["rows"]] == [3, 0]
    for name in ("dynamic_balance.csv", "dynamic_balance.columns.csv", "dynamic_balance.json",
                 "dynamic_balance.html"):
        assert (out / name).is_file(), name
    columns = (out / "dynamic_balance.columns.csv").read_text(encoding="utf-8")
    assert "min_normal_force_N" in columns and "3: no lift" in columns
    html = (out / "dynamic_balance.html").read_text(encoding="utf-8")
    text = visible_text(html)
    for heading in ("Scores: controller × mode by slope", "Margins of every run", "Worst run: lqr in joystick on 6°",
                    "What the model leaves out", "tyre compliance"):
        assert heading in text, heading
    heat = [f for f in page_figures(html) if f["data"][0]["type"] == "heatmap"]
    assert len(heat) == 1 and heat[0]["data"][0]["z"] == [[3, 0]]
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = open_clean(browser, out / "dynamic_balance.html", min_charts=2)
        assert page.locator("tr.row-differs").count() == 1  # the lqr / joystick row, with its tip at 6°
        page.close()
        browser.close()
