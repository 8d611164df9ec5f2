"""Benchmarks of the batch hybrid wheelie simulator (registered in run.py).

``wheelie_batch_vs_solve_ivp``: per-run throughput of sim.wheelie_batch (compiled, 2 threads) against
a plain SciPy solve_ivp loop (wheelie_baseline.py, rtol 1e-6) on the seed000 scenario with the
paper's gains, users drawn from the population study's box; the accuracy of both against the exact
simulator (sim.hybrid, DOP853 at rtol 1e-8, events located) on the same users.

``wheelie_population_64k``: the shipped 65,536-user study run end to end in a subprocess
(`wheeliekit sweep run wheelie_population_64k --out DIR --workers 2`, command start to exports),
its peak memory (coordinator + workers RSS, psutil) and its wall time against the plain loop's
time for as many runs, estimated from a sample of the study's own first points.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BOX = {"user.mass": (50.0, 110.0), "user.stature": (1.50, 2.00), "user.offset": (-0.05, 0.12)}


def _users(n: int, seed: int = 7) -> list[dict]:
    rng = np.random.default_rng(seed)
    return [{k: float(rng.uniform(lo, hi)) for k, (lo, hi) in BOX.items()} for _ in range(n)]


def _bodies(users):
    from wheeliekit.models import compose
    from wheeliekit.params import preset
    base = preset()
    return [compose(base.replace(**u)) for u in users]


def _plain_runs(bodies, scenario) -> tuple[float, float, list[dict]]:
    """Per-run wall and CPU time (s) of the plain SciPy script, and its results."""
    from wheelie_baseline import simulate

    from wheeliekit.control.wheelie import PAPER_K
    start, cpu = time.perf_counter(), time.process_time()
    runs = [simulate(b, PAPER_K, None, scenario) for b in bodies]
    return (time.perf_counter() - start) / len(bodies), (time.process_time() - cpu) / len(bodies), runs


def wheelie_batch_vs_solve_ivp(n_batch: int = 2048, n_single: int = 24) -> dict:
    """Per run: the batch simulator (metrics included) against the plain solve_ivp loop; the
    accuracy of both against the exact simulator on n_single users. The first call's compile time
    is measured with an empty code cache (a temporary folder)."""
    os.environ["WHEELIEKIT_CACHE"] = tempfile.mkdtemp(prefix="wheeliekit-bench-cache-")
    from wheeliekit.control.wheelie import paper_gains
    from wheeliekit.robustness.wheelie_families import StabilityCriterion, case_metrics, simulate_cases_batch
    from wheeliekit.sim import seed000_scenario, simulate_wheelie
    from wheeliekit.sim.wheelie_batch import WheelieBatchOptions, prepare

    scenario, law, criterion = seed000_scenario(), paper_gains(), StabilityCriterion()
    options = WheelieBatchOptions(threads=2)
    bodies = _bodies(_users(n_batch))
    start = time.perf_counter()
    prepare(law, scenario, options)
    compile_s = time.perf_counter() - start
    start, cpu = time.perf_counter(), time.process_time()
    metrics, res = simulate_cases_batch(bodies, law, scenario, criterion, options)
    batch_s, batch_cpu = (time.perf_counter() - start) / n_batch, (time.process_time() - cpu) / n_batch
    picks = np.linspace(0, n_batch - 1, n_single).astype(int)
    plain_s, plain_cpu, plain = _plain_runs([bodies[k] for k in picks], scenario)
    d_final = {"batch": [], "plain": []}
    d_J = {"batch": [], "plain": []}
    agree = {"batch": 0, "plain": 0}
    for k, p in zip(picks, plain):
        run = simulate_wheelie(bodies[k], law, scenario)
        exact = case_metrics(run, scenario, criterion)
        final = run.frame.iloc[-1][["phi", "dphi", "theta", "dtheta"]].to_numpy(float)
        d_final["batch"].append(np.max(np.abs(final - res.final[:, k])))
        d_final["plain"].append(np.max(np.abs(final - p["final"])))
        d_J["batch"].append(abs(metrics[k]["J_rise"] / exact["J_rise"] - 1))
        d_J["plain"].append(abs(p["J_rise"] / exact["J_rise"] - 1))
        agree["batch"] += metrics[k]["stable"] == exact["stable"]
        agree["plain"] += p["stable"] == exact["stable"]
    return {"value": plain_s / batch_s, "unit": "throughput ratio (per run)", "goal": 100.0,
            "batch_per_run_ms": 1e3 * batch_s, "solve_ivp_per_run_ms": 1e3 * plain_s,
            "batch_cpu_per_run_ms": 1e3 * batch_cpu, "solve_ivp_cpu_per_run_ms": 1e3 * plain_cpu,
            "cpu_ratio": plain_cpu / batch_cpu,
            "first_call_compile_s": compile_s, "runs_batch": n_batch, "runs_compared": n_single,
            "batch_max_final_state_difference": float(max(d_final["batch"])),
            "solve_ivp_max_final_state_difference": float(max(d_final["plain"])),
            "batch_max_J_rise_rel_difference": float(max(d_J["batch"])),
            "solve_ivp_max_J_rise_rel_difference": float(max(d_J["plain"])),
            "batch_verdicts_equal": f"{agree['batch']}/{n_single}",
            "solve_ivp_verdicts_equal": f"{agree['plain']}/{n_single}",
            "load_average_at_start": os.getloadavg()[0]}


def _tree_rss_mb(proc) -> float:
    import psutil
    total = 0
    for p in [proc, *proc.children(recursive=True)]:
        try:
            total += p.memory_info().rss
        except psutil.Error:
            continue
    return total / 2 ** 20


def wheelie_population_64k_no_chunk(plain_sample: int = 50) -> dict:
    """The same 65,536-user study as a user writes it, without ``chunk`` (the task's default chunks)."""
    from wheeliekit.sweeps.shipped import shipped_text

    text = shipped_text("wheelie_population_64k")
    own = "\n".join(line for line in text.splitlines() if not line.startswith("chunk"))
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "my_population.toml"
        spec.write_text(own.replace('name = "wheelie-population-64k"', 'name = "my-population"'))
        return wheelie_population_64k(plain_sample, study=str(spec))


def wheelie_population_64k(plain_sample: int = 50, study: str = "wheelie_population_64k") -> dict:
    """The 65,536-user study end to end on 2 workers (command start to exports) against the plain
    loop's estimated time for as many runs (its per-run time from the study's first points);
    ``study`` a shipped name or a TOML file of the same points."""
    import pandas as pd
    import psutil

    from wheeliekit.control.wheelie import paper_gains
    from wheeliekit.sim import seed000_scenario
    from wheeliekit.sim.wheelie_batch import prepare
    from wheeliekit.sweeps import count_points, expand
    from wheeliekit.sweeps.shipped import load_shipped
    from wheeliekit.sweeps.tasks.wheelie_simulate import batch_options as _batch_options

    spec = load_shipped("wheelie_population_64k")  # the points (a file given as ``study`` has the same)
    n = count_points(spec)
    start = time.perf_counter()
    prepare(paper_gains(), seed000_scenario(), _batch_options())  # the once-per-machine compile, if not cached
    prepare_s = time.perf_counter() - start
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "wheeliekit", "sweep", "run", study,
                                 "--out", f"{tmp}/pop", "--workers", "2"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        watched, peak = psutil.Process(proc.pid), 0.0
        while proc.poll() is None:
            try:
                peak = max(peak, _tree_rss_mb(watched))
            except psutil.Error:
                pass
            time.sleep(0.2)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        results = pd.read_csv(f"{tmp}/pop/results.csv", usecols=["status", "stable"])
    points = [p.inputs for p in _first(expand(spec), plain_sample)]
    plain_s, plain_cpu, _ = _plain_runs(_bodies([{k: v for k, v in p.items() if k in BOX} for p in points]),
                                        seed000_scenario())
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"value": plain_s * n / wall, "unit": "plain-loop time / study wall time", "goal": 50.0,
            "wall_s": wall, "points": n, "points_per_s": n / wall, "exit_code": proc.returncode,
            "done": int((results["status"] == "done").sum()), "stable": int(results["stable"].fillna(False).sum()),
            "peak_memory_mb": peak, "peak_memory_goal_mb": 1000.0, "cpu_s": cpu,
            "plain_loop_per_run_ms": 1e3 * plain_s, "plain_loop_estimate_s": plain_s * n,
            "plain_loop_cpu_per_run_ms": 1e3 * plain_cpu, "cpu_ratio": plain_cpu * n / cpu,
            "plain_sample_runs": plain_sample, "prepare_s": prepare_s, "load_average_at_start": load}


def _first(it, n):
    out = []
    for x in it:
        if len(out) == n:
            break
        out.append(x)
    return out
