"""The dynamic-stability battery of the seed-000 chair (robustness.dynamic_stability): its shape, the 10°
start at the motor's limit at two offsets, the scores against the slope, each designed controller on one
slope, gains by name and given, the worst instant and the chair drawn there, checks that fail when they
should (no motor, a huge motor), the fitting table's dynamic columns, the CLI's files and inputs, and
its page in Chromium. Each check prints expected, ours and the tolerance."""

import math
from dataclasses import replace

import numpy as np
import pytest

from conftest import CHROMIUM, CHROMIUM_ARGS, open_clean, page_figures  # noqa: E402 — shared helpers
from wheeliekit.cli import main
from wheeliekit.control.wheelie import PAPER_K
from wheeliekit.models import compose
from wheeliekit.models.wheelie import liftoff
from wheeliekit.params import preset
from wheeliekit.reports.chair_drawing import chair_pose
from wheeliekit.robustness.dynamic_stability import (CONTROLLERS, DEFAULT_CONTROLLERS, DEFAULT_SLOPES_DEG,
                                                     DynamicOptions,
                                                     DYNAMIC_COLUMNS, MANOEUVRES, ROBUST_BOX, controller_gains,
                                                     dynamic_battery, dynamic_scores, worst_instant, worst_run)
from wheeliekit.robustness.fitting import failing_criteria, fitting_table

TORQUE_MAX = 60.0  # N·m: the fitting table's default motor limit


def _at(offset: float):
    return preset().replace(**{"user.offset": offset})


@pytest.fixture(scope="module")
def batteries():
    """The default battery (none and paper, 0–10°) at offsets −0.05 m and +0.10 m."""
    return {d: dynamic_battery(_at(d), TORQUE_MAX) for d in (-0.05, 0.10)}


def _row(frame, controller, manoeuvre, slope):
    rows = frame[(frame["controller"] == controller) & (frame["manoeuvre"] == manoeuvre)
                 & (frame["slope_deg"] == slope)]
    assert len(rows) == 1
    return rows.iloc[0]


def test_the_battery_has_one_row_per_controller_manoeuvre_and_slope(batteries):
    for frame in batteries.values():
        expected = len(DEFAULT_CONTROLLERS) * len(MANOEUVRES) * len(DEFAULT_SLOPES_DEG)
        print(f"rows: expected {expected}, ours {len(frame)}, tolerance 0")
        assert len(frame) == expected and list(frame.columns) == list(DYNAMIC_COLUMNS)
        assert not frame.duplicated(["controller", "manoeuvre", "slope_deg"]).any()
        assert set(frame["score"]) <= {0, 1, 2, 3} and frame["reason"].str.len().min() > 0
        # the model's slope: uphill for the backward manoeuvres, downhill for the forward ones
        signs = np.sign(frame["slope"]) * np.where(frame["direction"] == "forward", -1, 1)
        assert (signs[frame["slope_deg"] > 0] == 1).all()
        # a tip's peak pitch reaches the tipping pitch; a run that did not tip stays short of it
        tipped = frame["score"] == 0
        assert (frame.loc[tipped, "pitch_margin"] <= 1e-9).all()
        assert (frame.loc[~tipped, "pitch_margin"] > 0).all()


def test_a_10_degree_start_at_the_bound_tips_the_chair_back_at_minus_5_cm_and_not_at_plus_10_cm(batteries):
    behind = _row(batteries[-0.05], "none", "start", 10.0)
    ahead = _row(batteries[0.10], "none", "start", 10.0)
    print(f"−0.05 m, 10° start: expected score 0 (tipped back), ours {behind['score']} ({behind['reason']})")
    assert behind["score"] == 0 and behind["verdict"] == "tipped back" and math.isfinite(behind["tip_s"])
    # +0.10 m: the casters do not even lift — the lift-off torque on 10° (eq 62 on the slope) exceeds the bound
    body = replace(compose(_at(0.10)), slope=math.radians(10.0))
    tau_nf = float(liftoff()(body.to_vector(), body.dx_cg, body.h_cg)[1])
    print(f"+0.10 m, 10° start: expected score 3 (no lift, τ_nf {tau_nf:.1f} N·m > {TORQUE_MAX:g}), ours "
          f"{ahead['score']} ({ahead['reason']}); least caster load {ahead['min_normal']:.1f} N, expected > 0")
    assert tau_nf > TORQUE_MAX
    assert ahead["score"] == 3 and ahead["verdict"] == "no lift" and ahead["min_normal"] > 0
    # the paper's gains catch the −0.05 m lift: no tip on any slope
    paper = batteries[-0.05]
    paper = paper[(paper["controller"] == "paper") & (paper["manoeuvre"] == "start")]
    print(f"paper's gains, −0.05 m start: expected scores ≥ 1, ours {paper['score'].tolist()}")
    assert (paper["score"] >= 1).all()


def test_a_steeper_slope_never_scores_better_without_assist(batteries):
    for d, frame in batteries.items():
        for (controller, manoeuvre), rows in frame.groupby(["controller", "manoeuvre"]):
            scores = rows.sort_values("slope_deg")["score"].to_numpy()
            rises = np.flatnonzero(np.diff(scores) > 0)
            if controller == "none":
                print(f"{d:+.2f} m {controller} {manoeuvre}: expected non-increasing, ours {scores.tolist()}")
                assert not rises.size
                continue
            # the exception, with the paper's gains: a wheelie that persists (1) on a gentle slope becomes a
            # touchdown (2) on a steeper one, where the law, at its bound, cannot hold the wheelie and the
            # chair comes down rolling back down the slope — never a tip after a slope that did not tip
            for k in rises:
                steeper = rows.sort_values("slope_deg").iloc[k + 1]
                print(f"{d:+.2f} m paper {manoeuvre} {steeper['slope_deg']:g}°: expected 1 → 2 rolling back, ours "
                      f"{scores[k]} → {scores[k + 1]}, {steeper['final_speed']:+.2f} m/s")
                assert (scores[k], scores[k + 1]) == (1, 2) and steeper["final_speed"] < 0
            assert not (0 in scores and np.any(scores[np.argmax(scores == 0):] > 0))


@pytest.mark.parametrize("controller", [c for c in CONTROLLERS if c not in DEFAULT_CONTROLLERS])
def test_each_designed_controller_runs_on_one_slope_and_catches_the_start_that_tips_without_it(controller):
    frame = dynamic_battery(_at(-0.05), TORQUE_MAX, [10.0], [controller])
    start, stop = _row(frame, controller, "start", 10.0), _row(frame, controller, "stop_forward", 10.0)
    K = controller_gains(controller, _at(-0.05))
    print(f"{controller} (K = {np.round(K, 2).tolist()}), −0.05 m, 10°: expected a row per manoeuvre scored 0–3, the start "
          f"caught (≥ 1; 0 without assist), the stop forward 3; ours {frame['score'].tolist()} ({start['reason']})")
    assert len(frame) == len(MANOEUVRES) and set(frame["score"]) <= {0, 1, 2, 3}
    assert start["score"] >= 1 and f"the {controller} gains while the casters are up" in start["reason"]
    assert stop["score"] == 3 and K.shape == (3,) and np.all(K < 0)


def test_gains_by_name_and_gains_given_run_the_same_and_the_robust_box_is_the_sweeps():
    from wheeliekit.sweeps.tasks.robust_k import DEFAULT_BOX

    assert ROBUST_BOX == DEFAULT_BOX and controller_gains("none", preset()) is None
    named = dynamic_battery(_at(0.0), TORQUE_MAX, [3.0], ["paper"])
    given = dynamic_battery(_at(0.0), TORQUE_MAX, [3.0], {"mine": PAPER_K})
    print(f"paper by name vs given: expected the same scores and margins, ours {named['score'].tolist()} "
          f"{given['score'].tolist()}, tolerance 0")
    assert given["controller"].unique().tolist() == ["mine"]
    assert named["score"].tolist() == given["score"].tolist()
    assert np.array_equal(named["pitch_margin"], given["pitch_margin"])


def test_the_worst_instant_is_the_peak_pitch_and_the_chair_is_drawn_there():
    frame = dynamic_battery(_at(-0.05), TORQUE_MAX, [10.0], ["none"], series=True)
    k, i = worst_instant(frame)
    run, row = frame.attrs["series"][k], frame.loc[k]
    print(f"worst instant: expected the worst run {worst_run(frame)} at its peak pitch {row['peak_pitch']:.4f} rad, "
          f"ours run {k}, {run['pitch'].iloc[i]:.4f} rad at {run['t'].iloc[i]:.3f} s")
    assert k == worst_run(frame) and run["pitch"].iloc[i] == pytest.approx(row["peak_pitch"], abs=1e-12)
    chair = frame.attrs["chair"]
    pose = chair_pose(chair["points"], chair["phi0"], run["phi"].iloc[i], run["theta"].iloc[i], com=chair["com"])
    axle_x = chair["points"]["wheel_radius"] * run["theta"].iloc[i]
    # tipped back past the fall pitch: the centre of mass of user and frame is behind the rear axle
    print(f"centre of mass x − axle x: expected < 0, ours {pose['com'][0][0] - axle_x:+.3f} m")
    assert pose["com"][0][0] < axle_x
    # a forward pitch γ about the caster axle keeps the caster on the ground and lifts the rear axle
    points, gamma = chair["points"], 0.2
    tipped = chair_pose(points, chair["phi0"], chair["phi0"] + gamma, caster_at=1.0)
    cx, cy = np.array(tipped["caster"][0]), np.array(tipped["caster"][1])
    rear_y = np.array([y for y in tipped["wheel"][1] if y is not None])
    print(f"γ = {gamma} rad: expected the caster's centre at (1.0, r), ours ({cx[:-1].mean():.4f}, "
          f"{cy[:-1].mean():.4f}); the rear wheel off the ground: lowest point {rear_y.min():.3f} m > 0")
    assert cx[:-1].mean() == pytest.approx(1.0, abs=1e-9)
    assert cy[:-1].mean() == pytest.approx(points["caster_radius"], abs=1e-9) and rear_y.min() > 0.05


def test_a_stop_forward_whose_wheels_never_lift_is_drawn_at_their_least_load():
    from wheeliekit.reports.dynamic_pages import worst_chair

    frame = dynamic_battery(_at(0.10), 3000.0, [6.0], ["none"], series=True)
    stop = frame[frame["manoeuvre"] == "stop_forward"]  # unloaded (would skid): γ stays 0
    stop.attrs = frame.attrs
    k, i = worst_instant(stop)
    run = frame.attrs["series"][k]
    print(f"stop forward at 3000 N·m: expected drawn at the rear wheels' least load {stop.loc[k, 'min_normal']:.1f} N, "
          f"ours {run['normal'].iloc[i]:.1f} N at {run['t'].iloc[i]:.3f} s ({stop.loc[k, 'verdict']})")
    assert run["normal"].iloc[i] == pytest.approx(stop.loc[k, "min_normal"], abs=1e-9) and i > 0
    title = worst_chair(stop).layout.title.text
    print(f"its title: {title!r}")
    assert title.startswith("stop_forward on 6° downhill, controller none: t = ") and "pitch γ = 0.000 rad" in title


def test_no_motor_cannot_lift_and_a_huge_one_tips_or_unloads():
    weak = dynamic_battery(_at(-0.05), 0.0, [0.0], ["none"])
    motor = weak[weak["manoeuvre"].isin(MANOEUVRES[:3])]  # the steps and the block coast: no motor in them
    print(f"τ_max 0: expected start 3, stop_forward 3, stop_reverse 3, ours {motor['score'].tolist()}")
    assert len(motor) == 3 and (motor["score"] == 3).all()
    strong = dynamic_battery(_at(0.10), 2000.0, [0.0], ["none"])
    start, stop = _row(strong, "none", "start", 0.0), _row(strong, "none", "stop_forward", 0.0)
    print(f"τ_max 2000 N·m at +0.10 m: expected start 0, stop_forward 2 (unloaded, would skid), ours "
          f"{start['score']}, {stop['score']} ({stop['verdict']})")
    assert start["score"] == 0 and stop["score"] == 2 and stop["verdict"] == "unloaded (would skid)"
    assert dynamic_scores(strong) == (0, 2)


def test_the_fitting_table_has_dynamic_scores_only_when_asked():
    base, users = preset(), [(1.75, 75.0)]
    plain = fitting_table(base, users, TORQUE_MAX, 0.05, offsets=[0.10]).frame
    print(f"without dynamic: expected empty scores, ours {plain['dynamic_rear_score'].tolist()}")
    assert plain["dynamic_rear_score"].isna().all() and plain["dynamic_forward_score"].isna().all()
    assert "dynamic_ok" not in plain
    asked = fitting_table(base, users, TORQUE_MAX, 0.05, offsets=[-0.05, 0.10], min_dynamic_score=1).frame
    rear, forward = asked["dynamic_rear_score"].tolist(), asked["dynamic_forward_score"].tolist()
    # forward: the steps down — at −0.05 m the chair tips back off them, at +0.10 m the casters lift and land
    print(f"with --min-dynamic-score 1: expected rear [0, 3], forward [0, 2], ours {rear}, {forward}")
    assert rear == [0, 3] and forward == [0, 2]
    assert asked["dynamic_ok"].tolist() == [False, True]
    assert "dynamic" in failing_criteria(asked.iloc[0]).split("+") and not asked.iloc[0]["ok"]


@pytest.fixture(scope="module")
def cli_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("dynamic")
    assert main(["dynamic-stability", "--offset", "-0.05", "--slopes", "0,10", "--out", str(out)]) == 0
    return out


def test_the_cli_writes_the_table_its_columns_and_the_page(cli_out):
    import pandas as pd

    table = pd.read_csv(cli_out / "dynamic_stability.csv")
    columns = pd.read_csv(cli_out / "dynamic_stability.columns.csv")
    print(f"CLI rows: expected 24 (2 controllers × 6 manoeuvres × 2 slopes), ours {len(table)}, tolerance 0")
    assert len(table) == 2 * len(MANOEUVRES) * 2 == 24 and list(table.columns) == list(DYNAMIC_COLUMNS)
    assert list(columns["name"]) == list(DYNAMIC_COLUMNS) and columns["meaning"].str.len().min() > 0
    figures = page_figures((cli_out / "dynamic_stability.html").read_text())
    print(f"charts: expected 4 (two score maps, the worst run's pitch, the chair at its worst instant), ours "
          f"{len(figures)}")
    assert len(figures) == 4
    # the worst run: no assist at −0.05 m, a tip back (a 10° start, or a step down: both end at the fall
    # pitch); drawn at its peak pitch, the fall pitch
    title = figures[3]["layout"]["title"]["text"]
    worst = table.loc[worst_run(table)]
    expected = f"{worst['manoeuvre']} on {worst['slope_deg']:g}°"
    print(f"the chair's title: expected {expected!r}, controller none and the fall pitch, ours {title!r}")
    assert worst["verdict"] == "tipped back" and worst["controller"] == "none"
    assert title.startswith(expected) and "controller none: t = " in title and "(φ = -0.600 rad)" in title
    names = [trace.get("name") for trace in figures[3]["data"]]
    assert {"ground", "wheel", "caster", "frame", "centre of mass (user and frame)"} <= set(names)


@pytest.mark.parametrize("args, words", [
    (["--slopes", "25"], "slope 25.0°"), (["--slopes", "0,x"], "--slopes"),
    (["--controllers", "none,pid"], "'pid' is not known"), (["--torque-max", "-1"], "--torque-max"),
    (["--ramp-time", "-1"], "--ramp-time"), (["--step-speed", "0"], "--step-speed"),
    (["--step-depths", "0.4"], "--step-depths"), (["--block-height", "0.2"], "below the caster radius"),
    (["--block-speed", "9"], "--block-speed")])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, args, words):
    out = tmp_path / "out"
    code = main(["dynamic-stability", *args, "--out", str(out)])
    err = capsys.readouterr().err
    print(f"{args}: expected exit 2, ours {code}; {err.strip()}")
    assert code == 2 and len(err.strip().splitlines()) == 1 and words in err and not out.exists()


def test_the_page_opens_in_chromium_without_console_errors(cli_out):
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = open_clean(browser, cli_out / "dynamic_stability.html", min_charts=4)
        assert page.get_by_text("tipped back", exact=False).first.is_visible()
        # the chair at the worst instant: its title and every part drawn as a line, the centre of mass a marker
        chair = page.locator("div[data-chart=plotly]").nth(3)
        assert "controller none: t = " in chair.locator(".gtitle").first.text_content()
        lines = chair.locator(".scatterlayer .trace path.js-line")
        print(f"the chair's drawn lines: expected ≥ 7 (ground and the six parts), ours {lines.count()}")
        assert lines.count() >= 7 and chair.locator(".scatterlayer .trace .point").count() == 1
        page.close()
        browser.close()


@pytest.mark.parametrize("args", [["--min-dynamic-score", "5"], ["--min-dynamic-score", "1", "--no-dynamic"]])
def test_the_fitting_commands_dynamic_options_refuse_bad_input(tmp_path, capsys, args):
    out = tmp_path / "fitting"
    code = main(["fitting", *args, "--out", str(out)])
    err = capsys.readouterr().err
    print(f"fitting {args}: expected exit 2, ours {code}; {err.strip()}")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "--min-dynamic-score" in err and not out.exists()


def test_the_start_can_be_a_step_and_the_coasting_runs_take_their_stated_speeds_and_sizes():
    options = DynamicOptions(ramp_time=0.0, step_depths=(0.05,), step_speed=1.5, block_speed=0.5, block_height=0.04)
    frame = dynamic_battery(_at(-0.05), TORQUE_MAX, [0.0], ["none"], options)
    start, block = _row(frame, "none", "start", 0.0), _row(frame, "none", "block", 0.0)
    print(f"a step of 60 N·m at −0.05 m: expected a tip back sooner than with the 0.5 s ramp; ours "
          f"{start['tip_s']:.2f} s; the block at 0.5 m/s into 4 cm: expected stopped, ours {block['verdict']}")
    ramped = _row(dynamic_battery(_at(-0.05), TORQUE_MAX, [0.0], ["none"]), "none", "start", 0.0)
    assert start["score"] == 0 and start["tip_s"] < ramped["tip_s"]
    assert list(frame["manoeuvre"]) == ["start", "stop_forward", "stop_reverse", "step_down_5cm", "block"]
    assert block["verdict"] == "stopped" and block["score"] >= 2  # not a tip (2: the rear wheels hopped)
