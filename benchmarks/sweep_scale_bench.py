"""Sweeps at scale: a study-size series and a Dask worker series, on the cheapest task (the lift-off
torque, so the engine's own costs show).

``study_size_series``: the same grid study at 100,000 and 1,000,000 points, each ``wheeliekit sweep run
--workers 2`` as a process (the run, then its export: Parquet dataset, summary, page; no CSV above
200,000 points) with its wall time, points/s and the peak resident memory of the process and its
workers (sampled every 0.2 s), the run and the export timed apart (the run's JSON summary); ten million
points extrapolated from the two measured per-point costs (wall a + b·n; memory the larger of the two).

``dask_worker_series``: one 20,000-point study on a Dask ``LocalCluster`` of 1, 2 and 4 worker
processes (one thread each), and on the local pool of 2 workers, with points/s, points/s per worker,
the coordinator's commit rate (points / commit_s) and its own time per point (wall − waiting for
results, per point); the tables of every run are compared with the local pool's (identical).

``python benchmarks/sweep_scale_bench.py [--sizes 100000 1000000] [--json FILE]``; ``run.py --only
study_size_series`` / ``--only dask_worker_series``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cli_bench import ENV, _program
from process_memory import tree_rss_mb


GROUP_BYTES = 16  # the summary's aggregates per group with axes (sweeps.stream.Aggregates)


def _grid_study(points: int, name: str) -> str:
    """A lift-off-torque grid of about ``points`` points: stature × offset, the offset axis 250 long."""
    offsets = 250
    statures = max(1, round(points / offsets))
    return f"""
[study]
name = "{name}"
plant = "wheelie"
task = "liftoff-torque"
controllers = ["paper"]
[[axes]]
name = "user.stature"
grid = {{ start = 1.5, stop = 2.0, num = {statures} }}
[[axes]]
name = "user.offset"
grid = {{ start = -0.1, stop = 0.2, num = {offsets} }}
"""


def _folder_mb(path: Path) -> float:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file()) / 1e6


def one_size(points: int, workers: int = 2) -> dict:
    """One study of about ``points`` points run and exported by ``sweep run --workers`` as a process:
    wall [s], points/s, peak memory [MB] (process + workers), the run's own wall (its summary) and the
    export's (the rest), and the store's, the Parquet dataset's and the CSV's sizes [MB] (the page's shared scripts not counted)."""
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "study.toml"
        spec.write_text(_grid_study(points, f"bench-{points}"))
        load = os.getloadavg()[0]
        start = time.perf_counter()
        proc = subprocess.Popen([*_program(), "sweep", "run", str(spec), "--out", f"{tmp}/big", "--workers",
                                 str(workers), "--json"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                env=ENV, text=True)
        peak = 0.0
        while proc.poll() is None:
            peak = max(peak, tree_rss_mb(proc.pid))
            time.sleep(0.2)
        wall = time.perf_counter() - start
        summary = json.loads(proc.stdout.read())
        out = Path(tmp) / "big"
        store_mb = (out / "study.sqlite").stat().st_size / 1e6
        parquet_mb = _folder_mb(out / "results.parquet")
        csv_mb = (out / "results.csv").stat().st_size / 1e6 if (out / "results.csv").exists() else 0.0
        n = summary["total"]
    return {"points": n, "wall_s": round(wall, 2), "points_per_s": round(n / wall, 1), "peak_memory_mb": round(peak, 1),
            "run_wall_s": round(summary["wall_s"], 2), "startup_and_export_s": round(wall - summary["wall_s"], 2),
            "commit_s": round(summary["stages"]["commit_s"], 2), "store_mb": round(store_mb, 1),
            "parquet_mb": round(parquet_mb, 1), "csv_mb": round(csv_mb, 1), "csv_written": "results_csv" in summary["outputs"],
            "exit_code": proc.returncode, "load_average_at_start": load}


def study_size_series(sizes=(100_000, 1_000_000)) -> dict:
    """``one_size`` at each of ``sizes`` and ten million points extrapolated: wall from the two largest
    (a + b·n), memory the largest measured (a sampled study's does not grow with n; a full grid's
    summary adds GROUP_BYTES a point), output by its per-point size."""
    rows = [one_size(n) for n in sizes]
    big, small = rows[-1], rows[0]
    slope = (big["wall_s"] - small["wall_s"]) / (big["points"] - small["points"]) if len(rows) > 1 else \
        big["wall_s"] / big["points"]
    intercept = big["wall_s"] - slope * big["points"]
    ten = 10_000_000
    return {"value": big["peak_memory_mb"], "unit": f"MB peak at {big['points']:,} points",
            "goal": 600.0, "series": rows,
            "memory_ratio_largest_over_smallest": round(big["peak_memory_mb"] / small["peak_memory_mb"], 3),
            "ten_million_extrapolated": {"wall_s": round(intercept + slope * ten), "hours": round((intercept + slope * ten) / 3600, 2),
                                         "peak_memory_mb": max(r["peak_memory_mb"] for r in rows),
                                         # a full grid has a summary group a point: 16 bytes each more
                                         "peak_memory_mb_full_grid": round(big["peak_memory_mb"]
                                                                           + GROUP_BYTES * (ten - big["points"]) / 2**20, 1),
                                         "store_mb": round(big["store_mb"] / big["points"] * ten),
                                         "parquet_mb": round(big["parquet_mb"] / big["points"] * ten),
                                         "per_point_s": slope}}


def dask_worker_series(points: int = 20_000, workers=(1, 2, 4)) -> dict:
    """One ``points``-point study on a Dask LocalCluster of each of ``workers`` processes and on the local
    pool of 2: points/s, per worker, the coordinator's commit rate and its own time per point, and
    whether each table equals the local pool's."""
    import distributed

    from wheeliekit.sweeps import run_study
    from wheeliekit.sweeps.load import load_spec
    from wheeliekit.sweeps.results import results_frame

    def comparable(folder):
        frame, _ = results_frame(folder)
        return frame.drop(columns=[c for c in frame if c.startswith("run_")])

    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        spec_file = Path(tmp) / "study.toml"
        spec_file.write_text(_grid_study(points, "bench-dask"))
        spec = load_spec(spec_file)
        local = run_study(spec, Path(tmp) / "local", workers=2)
        reference = comparable(Path(tmp) / "local")
        runs = [("local pool, 2", None, local, Path(tmp) / "local")]
        for n in workers:
            with distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                                          dashboard_address=None) as cluster:
                folder = Path(tmp) / f"dask{n}"
                runs.append((f"Dask, {n}", n, run_study(spec, folder, scheduler=cluster.scheduler_address), folder))
        for label, n, summary, folder in runs:
            used = n or 2
            coordinator = max(0.0, summary.wall_s - summary.stages["wait_s"])
            rows[label] = {"workers": used, "wall_s": round(summary.wall_s, 2),
                           "points_per_s": round(summary.total / summary.wall_s, 1),
                           "points_per_s_per_worker": round(summary.total / summary.wall_s / used, 1),
                           "commit_points_per_s": round(summary.total / summary.stages["commit_s"], 0)
                           if summary.stages["commit_s"] > 0 else math.inf,
                           "coordinator_s_per_point": coordinator / summary.total,
                           "identical_to_local": bool(comparable(folder).equals(reference))}
    return {"value": rows[f"Dask, {max(workers)}"]["points_per_s"], "unit": f"points/s on {max(workers)} Dask workers",
            "points": points, "runs": rows, "cores": os.cpu_count(), "load_average": os.getloadavg()[0],
            "identical": all(r["identical_to_local"] for r in rows.values())}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="*", default=[100_000, 1_000_000])
    parser.add_argument("--dask", action="store_true", help="the Dask worker series instead")
    parser.add_argument("--json", type=Path, help="also write the result here")
    args = parser.parse_args(argv)
    result = dask_worker_series() if args.dask else study_size_series(tuple(args.sizes))
    text = json.dumps(result, indent=1, default=float)
    if args.json:
        args.json.write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
