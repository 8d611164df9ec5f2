import re

import pandas as pd
from conftest import visible_text

from wheeliekit.models import compose
from wheeliekit.params import preset
from wheeliekit.reports.sweep_pages import export_study
from wheeliekit.sweeps import load_spec, run_study, study_status
from wheeliekit.sweeps.results import FIXED_COLUMNS, RUN_COLUMNS, metric_columns
from wheeliekit.sweeps.tasks.balance_limits import TABLE_METRICS
from wheeliekit.sweeps.tasks.balance_simulate import BALANCE_METRICS
from wheeliekit.sweeps.tasks.base import LIMIT_METRICS
from wheeliekit.sweeps.tasks.wheelie_liftoff import LIFTOFF_METRICS
from wheeliekit.sweeps.tasks.wheelie_simulate import WHEELIE_SCENARIO_METRICS
from wheeliekit.sweeps.tasks.wheelie_torque import TORQUE_METRICS

# With the shoulder 10 cm behind the axle, the heaviest user puts the centre of mass behind the
# rear axle (φ0 < 0): no lift-off meets φ ≤ φ0 and IPOPT reports the problem infeasible.
LIFTOFF_STUDY = """
[study]
name = "liftoff-mass"
plant = "wheelie"
task = "liftoff"
controllers = ["paper"]
base = { "user.offset" = -0.1 }
[[axes]]
name = "user.mass"
values = [30.0, 60.0, 90.0, 200.0]
"""


def test_liftoff_study_keeps_point_status_and_names_solver_fields(tmp_path):
    spec_file = tmp_path / "study.toml"
    spec_file.write_text(LIFTOFF_STUDY)
    out = tmp_path / "out"
    run_study(load_spec(spec_file), out, workers=1)
    files = export_study(out)
    status = study_status(out)

    frame = pd.read_csv(files["results_csv"])
    assert set(frame["status"]) <= {"done", "failed"}
    assert (frame["status"] == "done").sum() == status["done"]
    assert (frame["status"] == "failed").sum() == status["failed"]
    assert {"solver_status", "solver_success", "solver_iterations"} <= set(frame.columns)
    assert not {"success", "metric_status"} & set(frame.columns)

    phi0 = {m: compose(preset().replace(**{"user.offset": -0.1, "user.mass": m})).phi0
            for m in frame["user.mass"]}
    failed = frame[~frame["solver_success"].astype(bool)]
    assert list(failed["user.mass"]) == [m for m, p in phi0.items() if p < 0] != []
    assert (failed["solver_status"] != "Solve_Succeeded").all() and failed["J"].isna().all()
    assert frame.loc[frame["solver_success"].astype(bool), "J"].gt(0).all()

    text = visible_text((out / "results.html").read_text(encoding="utf-8"))
    counts = re.search(r"(\d+) points stored, (\d+) done, (\d+) failed", text)
    assert counts and tuple(map(int, counts.groups())) == (status["total"], status["done"], status["failed"])

    dictionary = pd.read_csv(out / "results.columns.csv").set_index("name")
    assert dictionary.loc["solver_status", "meaning"].startswith("IPOPT")
    assert dictionary.loc["J", "unit"] == "N²·s" and dictionary.loc["rise_time", "unit"] == "s"


def test_no_task_records_a_metric_named_like_a_fixed_column():
    reserved = {*FIXED_COLUMNS, *RUN_COLUMNS}
    for names in (WHEELIE_SCENARIO_METRICS, LIFTOFF_METRICS, TORQUE_METRICS, BALANCE_METRICS,
                  LIMIT_METRICS, TABLE_METRICS):
        assert not reserved & set(names), names


def test_a_stored_metric_never_overwrites_a_fixed_or_input_column():
    """A store written before the solver fields were renamed still exports its own status."""
    stored = {"status": "Solve_Succeeded", "controller": "x", "run_host": "h", "J": 1.0}
    assert metric_columns(stored, {"controller": "paper", "user.mass": 70.0}) == {
        "metric_status": "Solve_Succeeded", "metric_controller": "x", "metric_run_host": "h", "J": 1.0}
