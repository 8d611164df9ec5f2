import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pandas as pd
import pytest

from wheeliekit.cli import main
from wheeliekit.errors import ConfigError, UnknownNameError
from wheeliekit.sweeps import count_points, expand, load_spec, run_study
from wheeliekit.sweeps.results import results_frame
from wheeliekit.sweeps.shipped import describe_shipped, load_shipped, resolve_spec
from wheeliekit.sweeps.worker import evaluate_chunk

TORQUE_STUDY = """
[study]
name = "torque-grid"
plant = "wheelie"
task = "liftoff-torque"
controllers = ["paper"]
[[axes]]
name = "user.stature"
grid = { start = 1.6, stop = 1.9, num = 7 }
[[axes]]
name = "user.offset"
values = [-0.05, 0.0, 0.05, 0.1]
[sampling]
method = "lhs"
n = 3
seed = 11
ranges = { "user.mass" = [55.0, 100.0] }
"""

# push-50N runs point by point on the exact simulator, slow enough to kill a run midway; initial-tilt
# would go through the batch simulator and finish its 48 points in two chunks
BALANCE_STUDY = """
[study]
name = "tilt"
plant = "balance"
task = "scenario"
controllers = ["lqr", "pi"]
modes = ["indoor"]
scenario = "push-50N"
metrics = ["stable", "max_abs_theta3"]
[[axes]]
name = "m4"
grid = { start = 60.0, stop = 120.0, num = 12 }
[[axes]]
name = "l4"
values = [0.3, 0.4]
"""


def write(tmp_path, text, name="study.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def comparable(out):
    frame, _ = results_frame(out)
    return frame[[c for c in frame.columns if not c.startswith("run_")]]


def test_points_are_deterministic_with_stable_ids(tmp_path):
    spec = load_spec(write(tmp_path, TORQUE_STUDY))
    a, b = list(expand(spec)), list(expand(load_spec(write(tmp_path, TORQUE_STUDY, "again.toml"))))
    assert [p.point_id for p in a] == [p.point_id for p in b]
    assert len(a) == count_points(spec) == 7 * 4 * 3 and len({p.point_id for p in a}) == len(a)
    masses = {p.inputs["user.mass"] for p in a}
    assert len(masses) == 3 and all(55 <= m <= 100 for m in masses)


@pytest.mark.parametrize("text, needle", [
    ("[study\nname = 'x'\n", "line 1"),
    ("[study]\nname = 'x'\nplant = 'wheelie'\ncolour = 3\n[[axes]]\nname='user.mass'\nvalues=[70.0]\n",
     "unknown key 'colour'"),
    ("[study]\nname = 'x'\nplant = 'tricycle'\n", "plant = 'tricycle' is not allowed"),
    ("[study]\nname = 'x'\nplant = 'wheelie'\ntask = 'fly'\n[[axes]]\nname='user.mass'\nvalues=[70.0]\n",
     "task = 'fly' is not allowed for plant 'wheelie'; expected one of scenario, liftoff, liftoff-torque"),
    ("[study]\nname = 'x'\nplant = 'wheelie'\n[[axes]]\nname='user.mass'\nvalues=[500.0]\n",
     "user.mass = 500.0 is not allowed; expected a number in [30.0, 200.0] kg"),
    ("[study]\nname = 'x'\nplant = 'wheelie'\n[[axes]]\nname='user.weight'\nvalues=[70.0]\n", "user.weight"),
    ("[study]\nname = 'x'\nplant = 'balance'\nmodes=['indoor']\n[[axes]]\nname='m9'\nvalues=[70.0]\n", "m9"),
    ("[study]\nname = 'x'\nplant = 'wheelie'\n[[axes]]\nname='user.mass'\nvalues='heavy'\n",
     "axes.0.values = 'heavy' is not allowed"),
    ("[study]\nname = 'x'\nplant = 'balance'\nmodes=['outdoor']\n[[axes]]\nname='m4'\nvalues=[70.0]\n",
     "modes: 'outdoor' is not allowed; expected one of freerun, indoor, joystick"),
    ("[study]\nname = 'x'\nplant = 'wheelie'\nmetrics=['speed']\n[[axes]]\nname='user.mass'\nvalues=[70.0]\n",
     "metrics: 'speed' is not recorded"),
])
def test_bad_specs_are_refused_and_nothing_is_created(tmp_path, capsys, text, needle):
    spec = write(tmp_path, text)
    out = tmp_path / "never"
    assert main(["sweep", "run", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and str(spec) in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_failing_point_is_recorded_not_fatal(tmp_path):
    spec = load_spec(write(tmp_path, TORQUE_STUDY))
    good = next(iter(expand(spec)))
    results = evaluate_chunk(spec.model_dump_json(), [
        {"point_id": "bad", "inputs": {**good.inputs, "user.mass": -1.0}},
        {"point_id": good.point_id, "inputs": good.inputs}])
    assert results[0]["status"] == "failed" and "user.mass" in results[0]["error"]
    assert results[1]["status"] == "done" and results[1]["metrics"]["tau_liftoff"] > 0


def test_folder_holding_another_study_is_refused(tmp_path):
    a = load_spec(write(tmp_path, TORQUE_STUDY))
    run_study(a, tmp_path / "out", workers=1)
    b = load_spec(write(tmp_path, BALANCE_STUDY, "b.toml"))
    with pytest.raises(ConfigError, match="holds a different study"):
        run_study(b, tmp_path / "out", workers=1)
    with pytest.raises(ConfigError, match="add --resume"):
        run_study(a, tmp_path / "out", workers=1)
    again = run_study(a, tmp_path / "out", workers=1, resume=True)
    assert again.computed == 0 and again.skipped == again.total


def test_results_do_not_depend_on_worker_count(tmp_path):
    spec = load_spec(write(tmp_path, TORQUE_STUDY))
    run_study(spec, tmp_path / "one", workers=1)
    run_study(spec, tmp_path / "two", workers=2)
    pd.testing.assert_frame_equal(comparable(tmp_path / "one"), comparable(tmp_path / "two"))


def test_dask_cluster_on_loopback_gives_the_local_table(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = load_spec(write(tmp_path, TORQUE_STUDY))
    run_study(spec, tmp_path / "local", workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        summary = run_study(spec, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert "Dask" in summary.executor and summary.done == summary.total
    pd.testing.assert_frame_equal(comparable(tmp_path / "local"), comparable(tmp_path / "dask"))


@pytest.mark.slow  # the 2-worker cluster above is the fast suite's; 1 and 4 processes take a minute more
@pytest.mark.parametrize("n_workers", [1, 4])
def test_dask_clusters_of_one_and_four_workers_give_the_local_table(tmp_path, n_workers):
    distributed = pytest.importorskip("distributed")
    spec = load_spec(write(tmp_path, TORQUE_STUDY))
    run_study(spec, tmp_path / "local", workers=2)
    with distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        summary = run_study(spec, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert summary.done == summary.total == 84
    pd.testing.assert_frame_equal(comparable(tmp_path / "local"), comparable(tmp_path / "dask"))


@pytest.mark.slow  # a killed worker, a lost scheduler and resume stay in the fast suite (test_sweeps_resilience)
def test_sigkill_mid_run_then_resume_equals_an_uninterrupted_run(tmp_path):
    spec_file = write(tmp_path, BALANCE_STUDY)
    killed, clean = tmp_path / "killed", tmp_path / "clean"
    cmd = [sys.executable, "-m", "wheeliekit", "sweep", "run", str(spec_file), "--workers", "2"]
    proc = subprocess.Popen(cmd + ["--out", str(killed)], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    done = 0
    while time.time() < deadline and done < 10:
        time.sleep(0.2)
        if (killed / "study.sqlite").exists():
            try:
                done = sqlite3.connect(killed / "study.sqlite").execute("SELECT COUNT(*) FROM results").fetchone()[0]
            except sqlite3.OperationalError:
                pass
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    partial = sqlite3.connect(killed / "study.sqlite").execute("SELECT COUNT(*) FROM results").fetchone()[0]
    assert 10 <= partial < 48, partial  # really killed mid-run
    assert subprocess.run(cmd + ["--out", str(killed), "--resume"], capture_output=True).returncode == 0
    assert subprocess.run(cmd + ["--out", str(clean)], capture_output=True).returncode == 0
    a, b = comparable(killed), comparable(clean)
    assert len(a) == 48 and a["point_id"].is_unique
    pd.testing.assert_frame_equal(a, b)
    exported = pd.read_csv(killed / "results.csv")
    assert list(exported["point_id"]) == sorted(exported["point_id"])


def test_status_and_export_cli(tmp_path, capsys):
    spec = write(tmp_path, TORQUE_STUDY)
    out = tmp_path / "o"
    assert main(["sweep", "run", str(spec), "--out", str(out), "--workers", "1", "--json"]) == 0
    capsys.readouterr()
    assert main(["sweep", "status", str(out), "--json"]) == 0
    status = json.loads(capsys.readouterr().out)
    assert status["done"] == status["total"] == 84 and status["failed"] == 0
    assert main(["sweep", "export", str(out)]) == 0
    for name in ("results.csv", "results.parquet", "summary.csv", "results.html", "results.columns.csv"):
        assert (out / name).exists()
    parquet = pd.read_parquet(out / "results.parquet")
    assert len(parquet) == 84
    assert main(["sweep", "status", str(tmp_path / "nothing")]) == 2


def test_shipped_studies_are_package_data_and_valid():
    rows = {r["name"]: r for r in describe_shipped()}
    assert {"quick", "table61", "table62", "table63", "table64", "table63_discrete_noise",
            "table64_discrete_noise", "balance_region", "balance_region_mc", "wheelie_grid",
            "wheelie_gains", "wheelie_population"} <= set(rows)
    assert rows["quick"]["points"] >= 200 and rows["wheelie_grid"]["points"] == 36
    assert all(r["description"] for r in rows.values())
    assert load_shipped("table64").table == "6.4"
    assert resolve_spec("quick").name == "quick"
    with pytest.raises(UnknownNameError, match="unknown study 'nope'"):
        resolve_spec("nope")


LIMITS_STUDY = """
[study]
name = "table-6.3-lqr"
plant = "balance"
task = "limits"
table = "6.3"
controllers = ["lqr", "robust"]
modes = ["joystick"]
model = "derived-fit"
certify = {certify}
"""


@pytest.mark.parametrize("certify", [True, False])
def test_limits_study_carries_the_certified_column_unless_told_not_to(tmp_path, certify):
    path = tmp_path / "t63.toml"
    path.write_text(LIMITS_STUDY.format(certify=str(certify).lower()))
    run_study(load_spec(path), tmp_path / "out", workers=1)
    frame, _ = results_frame(tmp_path / "out")
    tilt = frame[(frame["quantity"] == "chassis_longitudinal_lean") & (frame["condition"].astype(str) == "1")]
    if certify:
        assert (tilt["certified"] > 0.05).all() and (tilt["certified"] < tilt["limit"]).all()
        assert (tilt["certified_by"] == "NE").all()  # the nonlinear chair's ellipsoid (legend: CERTIFIED_BY)
        assert (tilt["certified_censored"].fillna("") == "").all()  # results, not the tilt box's bound
    else:
        assert "certified" not in frame or frame["certified"].isna().all()
