"""The shipped studies of one K for many users (robust K, φ-sensor offset, robust tuning): they load and expand, tiny
versions run through run_study and give the numbers of the direct functions, bad input is refused."""

import json

import numpy as np
import pandas as pd
import pytest

from wheeliekit.cli import main
from wheeliekit.control.state_feedback import StateFeedback
from wheeliekit.control.wheelie import PAPER_K
from wheeliekit.models import compose
from wheeliekit.ocp.robust_tuning import robust_tune
from wheeliekit.params import preset
from wheeliekit.robustness.sensor_error import GAIN_SCALES, OFFSETS, sensor_error_study
from wheeliekit.robustness.wheelie_certificates import WHEELIE_BOX
from wheeliekit.robustness.wheelie_families import simulate_cases_batch
from wheeliekit.sim.scenario import seed000_scenario
from wheeliekit.sweeps import count_points, expand, load_spec, run_study
from wheeliekit.sweeps import designs
from wheeliekit.sweeps.results import results_frame
from wheeliekit.sweeps.tasks import robust_k
from wheeliekit.sweeps.tasks.robust_k import DEFAULT_BOX, scaled_box
from wheeliekit.sweeps.tasks.wheelie_robust_tune import ROBUST_TUNE_METRICS
from wheeliekit.sweeps.tasks.wheelie_simulate import SENSOR_METRICS
from wheeliekit.sweeps.shipped import describe_shipped, load_shipped
from wheeliekit.sweeps.spec import ROBUST_DEFAULTS, Report

BOX = 'robust_box = { "user.mass" = [60.0, 90.0], "user.stature" = [1.60, 1.90], "user.offset" = [-0.05, 0.10] }'
S = 8  # the box's corners: a few seconds to tune


def write(tmp_path, text, name="study.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


@pytest.fixture(scope="module")
def robust_K():
    """The robust K as the direct function gives it (mean over the 8 corners, no per-user solves)."""
    r = robust_tune(WHEELIE_BOX, S, "mean", base=preset(), own=False)
    assert r.success
    return r.K


def test_the_robust_studies_are_shipped_and_expand():
    rows = {r["name"]: r for r in describe_shipped()}
    assert rows["wheelie_robust_population"]["points"] == 3 * 10_000
    assert rows["wheelie_sensor_offset"]["points"] == 3 * len(OFFSETS) * len(GAIN_SCALES) == 108
    assert rows["wheelie_robust_tuning"]["points"] == 2 * 4
    assert all(rows[n]["description"] for n in ("wheelie_robust_population", "wheelie_sensor_offset",
                                                "wheelie_robust_tuning"))
    assert DEFAULT_BOX == WHEELIE_BOX  # the README's box, the one the robust K defaults to
    sensor = load_shipped("wheelie_sensor_offset")
    assert sorted(sensor.axes[0].points()) == sorted(OFFSETS) and sensor.axes[1].points() == list(GAIN_SCALES)
    pop = load_shipped("wheelie_robust_population")
    assert pop.sampling.ranges == scaled_box(DEFAULT_BOX, 2.0) and pop.robust_box == DEFAULT_BOX
    tuning = load_shipped("wheelie_robust_tuning")
    points = list(expand(tuning))
    assert {(p.inputs["controller"], p.inputs["box_scale"]) for p in points} == {
        (c, b) for c in ("robust-mean", "robust-worst") for b in (0.25, 0.5, 1.0, 1.5)}


def test_older_studies_keep_their_hash():
    """robust_* unset, [criterion] unset, and [report] (given or not), leave the canonical form (and so
    every existing study folder) as it was."""
    spec = load_shipped("wheelie_gains")
    data = spec.model_dump(mode="json")
    assert data["criterion"] is None
    for k in (*ROBUST_DEFAULTS, "report", "criterion"):
        data.pop(k)
    assert spec.canonical() == json.dumps(data, sort_keys=True)
    mapped = spec.model_copy(update={"report": Report(map="J_rise")})
    assert mapped.canonical() == spec.canonical() and mapped.spec_hash == spec.spec_hash


def test_sensor_offset_study_gives_sensor_error_studys_numbers(tmp_path, robust_K):
    text = f"""
[study]
name = "tiny-sensor"
plant = "wheelie"
controllers = ["paper", "robust"]
scenario = "sensor-offset"
robust_scenarios = {S}
{BOX}
[[axes]]
name = "phi_sensor_offset"
values = [-0.1, 0.05]
[[axes]]
name = "gain_scale"
values = [0.8, 1.2]
"""
    spec = load_spec(write(tmp_path, text))
    assert count_points(spec) == 8
    out = tmp_path / "out"
    run_study(spec, out, workers=1)
    frame, _ = results_frame(out)
    assert (frame["status"] == "done").all() and set(SENSOR_METRICS) <= set(frame.columns)
    direct = sensor_error_study(compose(preset()), {"paper": PAPER_K, "robust": robust_K},
                                offsets=(-0.1, 0.05), gain_scales=(0.8, 1.2)).frame
    merged = frame.merge(direct, left_on=["controller", "phi_sensor_offset", "gain_scale"],
                         right_on=["law", "offset", "gain_scale"], suffixes=("", "_direct"))
    assert len(merged) == 8
    for m in SENSOR_METRICS:
        if m in ("ok", "reason"):
            assert (merged[m].astype(str) == merged[f"{m}_direct"].astype(str)).all(), m
        else:
            np.testing.assert_allclose(merged[m], merged[f"{m}_direct"], rtol=1e-9, atol=1e-12, err_msg=m)
    assert not merged.loc[merged["phi_sensor_offset"] == -0.1, "ok"].any()  # |v| > 1 m/s: a runaway
    assert run_study(spec, out, workers=1, resume=True).computed == 0


def test_robust_population_study_gives_the_batch_verdicts(tmp_path, robust_K):
    ranges = scaled_box(WHEELIE_BOX, 2.0)
    text = f"""
[study]
name = "tiny-population"
plant = "wheelie"
controllers = ["paper", "robust"]
scenario = "seed000"
metrics = ["stable", "reason", "J_rise"]
robust_scenarios = {S}
{BOX}
[sampling]
method = "random"
n = 6
seed = 3
ranges = {{ "user.mass" = {list(ranges["user.mass"])}, "user.stature" = {list(ranges["user.stature"])}, "user.offset" = {list(ranges["user.offset"])} }}
"""
    spec = load_spec(write(tmp_path, text))
    run_study(spec, tmp_path / "out", workers=1)
    frame, _ = results_frame(tmp_path / "out")
    assert (frame["status"] == "done").all() and len(frame) == 12
    names = list(WHEELIE_BOX)
    for law, K in (("paper", PAPER_K), ("robust", robust_K)):
        rows = frame[frame["controller"] == law].sort_values("seq")
        bodies = [compose(preset().replace(**{n: float(r[n]) for n in names})) for _, r in rows.iterrows()]
        metrics, _ = simulate_cases_batch(bodies, StateFeedback(np.asarray(K, float), name=law), seed000_scenario())
        assert list(rows["stable"]) == [m["stable"] for m in metrics]
        assert list(rows["reason"]) == [m["reason"] for m in metrics]
        np.testing.assert_allclose(rows["J_rise"], [m["J_rise"] for m in metrics], rtol=1e-9)


def test_robust_tuning_study_gives_robust_tunes_numbers(tmp_path):
    text = f"""
[study]
name = "tiny-tuning"
plant = "wheelie"
task = "robust-tune"
controllers = ["robust-mean"]
robust_scenarios = 2
{BOX}
[[axes]]
name = "box_scale"
values = [0.5]
"""
    spec = load_spec(write(tmp_path, text))
    run_study(spec, tmp_path / "out", workers=1)
    frame, _ = results_frame(tmp_path / "out")
    row = frame.iloc[0]
    assert row["status"] == "done" and set(ROBUST_TUNE_METRICS) <= set(frame.columns)
    box = {"user.mass": (67.5, 82.5), "user.stature": (1.675, 1.825), "user.offset": (-0.0125, 0.0625)}
    scaled = scaled_box(WHEELIE_BOX, 0.5)
    assert scaled.keys() == box.keys()
    assert all(scaled[k] == pytest.approx(v) for k, v in box.items())
    r = robust_tune(box, 2, "mean", base=preset())
    assert bool(row["solver_success"]) == r.success and row["solver_status"] == r.status
    np.testing.assert_allclose([row["K_phi"], row["K_dphi"], row["K_dtheta"]], r.K, rtol=1e-9)
    for k in ("J_mean", "J_worst", "J_mean_paper", "J_worst_paper", "regret_max", "regret_mean"):
        assert row[k] == pytest.approx(getattr(r, k), rel=1e-9), k
    assert row["paper_settled"] == r.paper_settled and row["scenarios"] == 2


@pytest.mark.parametrize("body, needle", [
    ('controllers = ["robust"]\nrobust_box = { "user.mass" = [60.0, 500.0] }',
     "robust_box: user.mass = 500.0 is not allowed"),
    ('controllers = ["robust"]\nrobust_box = { "user.weight" = [60.0, 90.0] }', "user.weight"),
    ('controllers = ["robust"]\nrobust_box = { "user.mass" = [90.0, 60.0] }', "low must be below high"),
    ('controllers = ["robust"]\nrobust_box = {}', "robust_box is empty"),
    ('controllers = ["robust"]\nrobust_box = { "user.mass" = "heavy" }', "robust_box.user.mass"),
    ('controllers = ["paper"]\nrobust_box = { "user.mass" = [60.0, 90.0] }', 'controller "robust"'),
    ('controllers = ["robust"]\nrobust_scenarios = 0', "robust_scenarios = 0 is not allowed"),
    ('controllers = ["robust"]\nrobust_objective = "median"', "robust_objective = 'median' is not allowed"),
    ('controllers = ["tuned"]\nscenario = "seed000"\n[[axes]]\nname = "phi_sensor_offset"\nvalues = [0.01]',
     "phi_sensor_offset"),
    ('controllers = ["paper"]\nscenario = "sensor-offset"\n[[axes]]\nname = "gain_scale"\nvalues = [0.0]',
     "gain_scale = 0.0 is not allowed"),
    ('controllers = ["paper"]\nscenario = "sensor-offset"\n[[axes]]\nname = "phi_sensor_offset"\nvalues = [0.7]',
     "phi_sensor_offset = 0.7 is not allowed"),
    ('task = "robust-tune"\ncontrollers = ["paper"]\n[[axes]]\nname = "box_scale"\nvalues = [1.0]',
     "controllers: 'paper' is not allowed for plant 'wheelie' and task robust-tune"),
    ('task = "robust-tune"\ncontrollers = ["robust-mean"]\n[[axes]]\nname = "box_scale"\nvalues = [10.0]',
     "box_scale = 10.0 is not allowed"),
    ('task = "robust-tune"\ncontrollers = ["robust-mean"]\n[[axes]]\nname = "user.mass"\nvalues = [70.0]',
     "user.mass: a robust-tune study's robust_box sets it"),
    ('task = "robust-tune"\ncontrollers = ["robust-mean"]\nrobust_objective = "worst"\n[[axes]]\nname = "box_scale"\nvalues = [1.0]',
     "robust_objective: a robust-tune study names its objectives in controllers"),
])
def test_bad_robust_input_is_refused_in_one_line(tmp_path, capsys, body, needle):
    head, _, rest = body.partition("\n[[axes]]")
    axes = f"[[axes]]{rest}" if rest else '[[axes]]\nname = "user.mass"\nvalues = [70.0]'
    spec = write(tmp_path, f'[study]\nname = "x"\nplant = "wheelie"\n{head}\n{axes}\n')
    out = tmp_path / "never"
    assert main(["sweep", "run", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and str(spec) in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_robust_box_on_the_balance_chair_is_refused(tmp_path, capsys):
    spec = write(tmp_path, '[study]\nname = "x"\nplant = "balance"\nmodes = ["indoor"]\ncontrollers = ["robust"]\n'
                           'robust_scenarios = 8\n[[axes]]\nname = "m4"\nvalues = [70.0]\n')
    assert main(["sweep", "run", str(spec), "--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err
    assert "robust_scenarios: only a wheelie study" in err and len(err.strip().splitlines()) == 1


def test_studies_command_lists_them(capsys):
    assert main(["studies", "--json"]) == 0
    names = {r["name"] for r in json.loads(capsys.readouterr().out)["studies"]}
    assert {"wheelie_robust_population", "wheelie_sensor_offset", "wheelie_robust_tuning"} <= names


FAILING_BOX_STUDY = """
[study]
name = "no-robust-K"
plant = "wheelie"
controllers = ["paper", "robust"]
robust_scenarios = 2
robust_box = { "user.offset" = [-0.2, -0.15] }
[[axes]]
name = "user.mass"
values = [75.0]
"""


def _failed_points(tmp_path):
    run_study(load_spec(write(tmp_path, FAILING_BOX_STUDY)), tmp_path / "out", workers=1)
    frame, _ = results_frame(tmp_path / "out")
    by = frame.set_index("controller")
    assert by.loc["paper", "status"] == "done"
    assert by.loc["robust", "status"] == "failed"
    return by.loc["robust", "error"]


def test_a_failed_robust_design_fails_its_points_not_the_study(tmp_path, monkeypatch):
    """The plumbing, with robust_tune replaced by one that does not converge."""
    import wheeliekit.ocp.robust_tuning as rt

    class Failed:
        success, status, K = False, "Infeasible_Problem_Detected", np.zeros(3)

    monkeypatch.setattr(rt, "robust_tune", lambda *a, **k: Failed())
    monkeypatch.setattr(designs, "CACHE", designs.DesignCache())  # the fake result must not outlive the test
    assert "did not converge (IPOPT: Infeasible_Problem_Detected)" in _failed_points(tmp_path)


@pytest.mark.slow
def test_a_box_that_cannot_lift_has_no_robust_K(tmp_path):
    """Offsets −0.2…−0.15 m put the centre of mass behind the axle (φ0 ≤ 0): IPOPT finds no K and
    the robust points record why, the paper's points run (about 20 s of IPOPT)."""
    assert _failed_points(tmp_path)


@pytest.mark.slow
def test_reproduces_sensor_table_is_the_shipped_study_and_equals_the_direct_study(tmp_path):
    """reproduce's 'beyond the paper' sensor table comes from the shipped study (robust K over the
    8 corners); it equals sensor_error_study with the same three Ks, run by run and in its verdicts."""
    from wheeliekit.ocp.gain_tuning import tune_gains
    from wheeliekit.reports.reproduce import _sensor_offset_study

    body = compose(preset())
    robust = robust_tune(WHEELIE_BOX, S, "mean", base=preset(), own=False)
    direct = sensor_error_study(body, {"paper": PAPER_K, "tuned": tune_gains(body).K, "robust": robust.K}).to_dict()
    study = _sensor_offset_study(tmp_path / "wheelie_sensor_offset")
    assert study["tolerated_offset"] == direct["tolerated_offset"] == {"paper": 0.07, "tuned": 0.05, "robust": 0.07}
    assert study["first_failure"] == direct["first_failure"]
    a, b = pd.DataFrame(direct["runs"]), pd.DataFrame(study["runs"])
    pd.testing.assert_frame_equal(a[b.columns].reset_index(drop=True), b.reset_index(drop=True), check_dtype=False)


def test_a_limit_search_bisects_the_tolerated_sensor_offset(tmp_path):
    """[limit] on phi_sensor_offset: the largest δ whose run is ok (drift ≤ 1 m/s) for the paper's K,
    between the grid's 0.07 rad (0.97 m/s) and 0.10 rad (1.39 m/s)."""
    text = """
[study]
name = "offset-limit"
plant = "wheelie"
controllers = ["paper"]
scenario = "sensor-offset"
[[axes]]
name = "gain_scale"
values = [1.0]
[limit]
name = "phi_sensor_offset"
low = 0.0
high = 0.2
tol = 0.002
"""
    run_study(load_spec(write(tmp_path, text)), tmp_path / "out", workers=1)
    row = results_frame(tmp_path / "out")[0].iloc[0]
    assert row["status"] == "done" and row["stable_at_low"] and not row["stable_at_high"]
    assert 0.07 < row["limit"] < 0.075 and row["limit_censored"] == ""
    censored = text.replace("high = 0.2", "high = 0.03").replace("offset-limit", "offset-limit-censored")
    run_study(load_spec(write(tmp_path, censored)), tmp_path / "censored", workers=1)
    row_c = results_frame(tmp_path / "censored")[0].iloc[0]  # stable at the top: at least 0.03, not a result
    assert row_c["limit"] == 0.03 and row_c["stable_at_high"] and row_c["limit_censored"] == "upper"
    speed = sensor_error_study(compose(preset()), {"paper": PAPER_K}, offsets=(row["limit"],), gain_scales=(1.0,))
    assert speed.frame.iloc[0]["ok"] and abs(speed.frame.iloc[0]["final_speed"]) == pytest.approx(1.0, abs=0.03)


def test_warm_up_tunes_the_robust_K_before_the_fork(tmp_path, robust_K, monkeypatch):
    """The local pool's warm_up designs "robust" in the coordinator: the forked workers find it in
    the process memo (keyed by box, S, objective and base) and never tune it again."""
    from wheeliekit.sweeps.worker import warm_up

    text = f"""
[study]
name = "warm"
plant = "wheelie"
controllers = ["robust"]
robust_scenarios = {S}
{BOX}
[[axes]]
name = "user.mass"
values = [70.0]
"""
    spec = load_spec(write(tmp_path, text))
    monkeypatch.setattr(designs, "CACHE", designs.DesignCache())
    warm_up(spec.model_dump_json())
    assert len(designs.entries(robust_k.ROBUST_KIND)) == 1
    (tuned,) = designs.entries(robust_k.ROBUST_KIND).values()
    assert robust_k.robust_design(spec, preset()) is tuned  # what a forked worker finds
    np.testing.assert_allclose(tuned.K, robust_K, rtol=1e-12)
