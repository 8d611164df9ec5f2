"""The wheelie scenario task of a sweep: a chunk of points is one call of the batch hybrid
simulator, with the exact simulator's verdicts and J_rise (within 0.5 %), and a bad point fails
alone."""

import numpy as np

from wheeliekit.control.wheelie import paper_gains
from wheeliekit.models import compose
from wheeliekit.robustness.wheelie_families import StabilityCriterion, case_metrics
from wheeliekit.sim import seed000_scenario, simulate_wheelie
from wheeliekit.sweeps import expand, load_spec
from wheeliekit.sweeps.shipped import describe_shipped
from wheeliekit.sweeps.tasks.wheelie_simulate import WHEELIE_SCENARIO_METRICS
from wheeliekit.sweeps.worker import evaluate_chunk

STUDY = """
[study]
name = "wheelie-corners"
plant = "wheelie"
task = "scenario"
controllers = ["paper"]
scenario = "seed000"
[[axes]]
name = "user.mass"
values = [60.0, 90.0]
[[axes]]
name = "user.offset"
values = [-0.05, 0.1]
"""


def test_a_chunk_is_one_batch_call_with_the_exact_verdicts(tmp_path, nominal):
    path = tmp_path / "study.toml"
    path.write_text(STUDY)
    spec = load_spec(path)
    points = [{"point_id": p.point_id, "inputs": p.inputs} for p in expand(spec)]
    bad = {"point_id": "bad", "inputs": {**points[0]["inputs"], "user.mass": 500.0}}
    results = evaluate_chunk(spec.model_dump_json(), [bad, *points])
    assert results[0]["status"] == "failed" and "user.mass" in results[0]["error"]
    walls = {r["wall_s"] for r in results}
    assert len(walls) == 1  # one call: its wall time shared by the points
    scenario, criterion = seed000_scenario(), StabilityCriterion()
    for p, r in zip(points, results[1:]):
        assert r["status"] == "done" and set(r["metrics"]) == set(WHEELIE_SCENARIO_METRICS)
        params = nominal.replace(**{k: v for k, v in p["inputs"].items() if k.startswith("user.")})
        exact = case_metrics(simulate_wheelie(compose(params), paper_gains(), scenario), scenario, criterion)
        m = r["metrics"]
        rel = abs(m["J_rise"] / exact["J_rise"] - 1)
        print(p["inputs"], f"J_rise batch {m['J_rise']:.6g} exact {exact['J_rise']:.6g} (rel {rel:.1e}, tol 5e-3);",
              m["reason"], "/", exact["reason"])
        assert m["stable"] == exact["stable"] and m["reason"] == exact["reason"]
        assert rel < 5e-3
        assert np.isclose(m["peak_torque"], exact["peak_torque"], atol=1e-3)


def test_the_64k_population_study_is_shipped():
    rows = {r["name"]: r for r in describe_shipped()}
    row = rows["wheelie_population_64k"]
    assert row["points"] == 65_536 and (row["plant"], row["task"]) == ("wheelie", "scenario")


RAMP_STUDY = """
[study]
name = "bounded-ramps"
plant = "wheelie"
task = "scenario"
controllers = ["paper"]
scenario = "ramp"
base = { "torque_max" = 60.0 }
[[axes]]
name = "slope"
values = [0.04, 0.0831, 0.38]
"""


def test_a_ramp_study_bounds_the_motor_and_judges_held_as_the_fitting_table_does(tmp_path, nominal):
    """torque_max in a study's base saturates its controllers (the points' peak torque is the bound, the
    rise's), and "stable" is robustness.ramps' held: the same verdicts and reasons as ramp_runs."""
    from wheeliekit.control.state_feedback import StateFeedback
    from wheeliekit.robustness.ramps import ramp_runs

    path = tmp_path / "study.toml"
    path.write_text(RAMP_STUDY)
    spec = load_spec(path)
    points = [{"point_id": p.point_id, "inputs": p.inputs} for p in expand(spec)]
    results = evaluate_chunk(spec.model_dump_json(), points)
    metrics = [r["metrics"] for r in results]
    runs = ramp_runs(compose(nominal), StateFeedback(paper_gains().K, torque_max=60.0), [0.04, 0.0831, 0.38], 0.5)
    print([(m["stable"], m["reason"], m["peak_torque"]) for m in metrics])
    assert all(r["status"] == "done" for r in results)
    assert [m["peak_torque"] for m in metrics] == [60.0] * 3
    assert [m["stable"] for m in metrics] == runs["held"].tolist() == [True, False, False]
    assert [m["reason"] for m in metrics] == runs["reason"].tolist()


def test_a_name_that_is_neither_an_input_nor_a_parameter_is_refused_with_the_inputs(tmp_path, capsys):
    from wheeliekit.cli import main

    path = tmp_path / "study.toml"
    path.write_text(RAMP_STUDY.replace('"torque_max" = 60.0', '"torque_maks" = 60.0'))
    assert main(["sweep", "run", str(path), "--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "torque_maks is not an input of wheelie/scenario" in err
    assert "(its inputs: slope, speed, ramp_at, torque_max)" in err and "WheelieParams" not in err
    assert not (tmp_path / "never").exists()
