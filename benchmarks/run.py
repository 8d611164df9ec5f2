"""wheeliekit benchmarks: `python benchmarks/run.py [--only NAME] [--json]`.

Each benchmark reports its measurement and a ratio against a baseline measured in the same run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import clinic_bench  # noqa: E402 — a clinic's five-user fitting table with curbs and ramps
import cli_bench  # noqa: E402 — whole commands as processes against the plain Opti script
import identify_bench  # noqa: E402 — identify as a process against a plain Opti fit
from process_memory import tree_rss_mb  # noqa: E402 — a process tree's resident memory
import liftoff_grid_bench  # noqa: E402 — lift-off grids: one NLP per worker, warm-started points
import robust_tuning_bench  # noqa: E402 — one K for many users
import studies_bench  # noqa: E402 — every shipped study as a user runs it
import sweep_scale_bench  # noqa: E402 — study sizes to a million points, Dask workers
import wheelie_bench  # noqa: E402 — the batch hybrid wheelie simulator's benchmarks


def _median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def liftoff_ocp_solve_s(repeat: int = 7) -> dict:
    """Nominal lift-off, Hermite–Simpson N = 100 (converged): solve wall time, vs a plain Opti script.

    Opti's solve() also sets its solver up, so the end-to-end ratio (build + solve) is reported too.
    """
    from opti_baseline import solve_with_opti

    from wheeliekit.models import compose
    from wheeliekit.ocp import LiftoffOptions, LiftoffProblem
    from wheeliekit.params import preset

    body = compose(preset())
    start = time.perf_counter()
    problem = LiftoffProblem(LiftoffOptions(nodes=100))
    build_s = time.perf_counter() - start
    ours = [problem.solve(body) for _ in range(repeat)]
    solve_s = statistics.median(r.solve_time_s for r in ours)
    baseline = [solve_with_opti(body, N=100) for _ in range(max(3, repeat // 2))]
    baseline_s = statistics.median(b["solve_s"] for b in baseline)
    baseline_total_s = statistics.median(b["total_s"] for b in baseline)
    end_to_end = _median_time(lambda: LiftoffProblem(LiftoffOptions(nodes=100)).solve(body), 3)
    return {"value": solve_s, "unit": "s", "goal": 0.5, "build_s": build_s,
            "build_and_solve_s": end_to_end, "baseline_opti_solve_s": baseline_s,
            "ratio_baseline_over_ours": baseline_s / solve_s,
            "baseline_opti_build_and_solve_s": baseline_total_s,
            "ratio_end_to_end": baseline_total_s / end_to_end,
            "J": ours[0].J, "J_baseline": baseline[0]["J"]}


SWEEP_POINTS = """
[study]
name = "bench-tilt"
plant = "balance"
task = "scenario"
controllers = ["lqr"]
modes = ["indoor"]
scenario = "initial-tilt"
[[axes]]
name = "m4"
grid = { start = 60.0, stop = 120.0, num = 50 }
[[axes]]
name = "l4"
values = [0.3, 0.4]
"""

BIG_STUDY = """
[study]
name = "bench-100k"
plant = "wheelie"
task = "liftoff-torque"
controllers = ["paper"]
[[axes]]
name = "user.stature"
grid = { start = 1.5, stop = 2.0, num = 400 }
[[axes]]
name = "user.offset"
grid = { start = -0.1, stop = 0.2, num = 250 }
"""


def sweep_workers_2_vs_1() -> dict:
    """Throughput of a 100-point closed-loop study (run_study, exports excluded), 2 workers vs 1;
    the better of two runs each, since this machine's cores are shared. With each kept run's time
    split (RunSummary.stages: the coordinator's warm_up, pool start, wait, commits, shutdown; the
    workers' chunk setup, designs, point work, idle and tail), the per-point work time (wall and
    CPU) with one core busy and with both, and the load average at start and end."""
    import tempfile

    from wheeliekit.sweeps import load_spec, run_study
    load = _load()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "study.toml"
        path.write_text(SWEEP_POINTS)
        spec = load_spec(path)
        one = min((run_study(spec, f"{tmp}/one{k}", workers=1) for k in range(2)), key=lambda s: s.wall_s)
        two = min((run_study(spec, f"{tmp}/two{k}", workers=2) for k in range(2)), key=lambda s: s.wall_s)
    point = [s.stages["compute_s"] / max(1, s.computed) for s in (one, two)]  # [1 worker, 2 workers]
    cpu = [s.stages["worker_cpu_s"] / max(1, s.computed) for s in (one, two)]
    return {"value": one.wall_s / two.wall_s, "unit": "throughput ratio", "goal": 1.7, "points": 100,
            "wall_1_worker_s": one.wall_s, "wall_2_workers_s": two.wall_s,
            "stages_1_worker": one.stages, "stages_2_workers": two.stages,
            "point_s_1_worker": point[0], "point_s_2_workers": point[1],
            "point_cpu_s_1_worker": cpu[0], "point_cpu_s_2_workers": cpu[1],
            "point_slowdown_2_workers": point[1] / point[0],
            "busy_fraction_2_workers": two.stages["worker_s"] / (2 * two.wall_s),
            "load_average_at_start": load, "load_average_at_end": _load()}


def sweep_100k_peak_memory_mb() -> dict:
    """Peak memory (coordinator + workers, sampled every 0.2 s) of a 100,000-point study (lift-off
    torque) run and exported on 2 workers: results stream to the store."""
    import subprocess
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "study.toml"
        spec.write_text(BIG_STUDY)
        start = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "wheeliekit", "sweep", "run", str(spec), "--out",
                                 f"{tmp}/big", "--workers", "2"], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        peak = 0.0
        while proc.poll() is None:
            peak = max(peak, tree_rss_mb(proc.pid))
            time.sleep(0.2)
        wall = time.perf_counter() - start
    return {"value": peak, "unit": "MB (sum over coordinator and workers)", "goal": 1000.0,
            "points": 100_000, "wall_s": wall, "points_per_s": 100_000 / wall}


def batch_vs_solve_ivp(n_batch: int = 256, n_single: int = 8) -> dict:
    """Per-point throughput of the batch simulator (Rosenbrock ROS34PW2 at 20 ms with located kinks
    and error-controlled substeps, compiled, 2 threads; the median of 3 calls) against a loop of scipy
    solve_ivp (LSODA, rtol 1e-7) on the same closed loop (Joystick, released at 0.1 rad, 10 s, user
    mass varied), for the LQR and for the sliding mode, on the chair with geometric inertias (the
    benchmark's plant since it exists) and on the fitted one (the tables'); accuracy = the largest
    final-state difference between the two. ``value`` is the smaller of the two laws' ratios."""
    import numpy as np

    from wheeliekit.control.balance_designs import design_balance, plant_params
    from wheeliekit.robustness.balance_limits import batch_inputs
    from wheeliekit.sim.balance import simulate_balance
    from wheeliekit.sim.balance_scenarios import balance_scenario
    from wheeliekit.sim.batch import simulate_batch

    out = {}
    masses = np.linspace(60.0, 140.0, n_batch)
    picks = np.linspace(0, n_batch - 1, n_single).astype(int)
    for plant, tag in (("derived", ""), ("derived-fit", "_fit")):
        params = plant_params(plant)
        inputs = batch_inputs(params, "joystick", [{"m4": m, "theta3_0": 0.1} for m in masses])
        for law in ("lqr", "smc"):
            controller = design_balance(law, "joystick", plant)
            start = time.perf_counter()
            simulate_batch(controller, *inputs, 10.0)  # compiles, or loads the cached code
            first = time.perf_counter() - start
            calls = []
            for _ in range(3):
                start = time.perf_counter()
                res = simulate_batch(controller, *inputs, 10.0)
                calls.append(time.perf_counter() - start)
            batch = statistics.median(calls) / n_batch
            start = time.perf_counter()
            diffs = []
            for k in picks:
                run = simulate_balance(params.model_copy(update={"m4": float(masses[k])}), controller,
                                       balance_scenario("initial-tilt", "joystick"))
                diffs.append(np.max(np.abs(np.array(list(run.final_state().values())) - res.final[:, k])))
            single = (time.perf_counter() - start) / n_single
            out.update({f"ratio_{law}{tag}": single / batch, f"batch_per_point_ms_{law}{tag}": 1e3 * batch,
                        f"solve_ivp_per_point_ms_{law}{tag}": 1e3 * single,
                        f"max_final_state_difference_{law}{tag}": float(max(diffs)),
                        f"steps_per_point_{law}{tag}": float(np.mean(res.steps)),
                        f"first_call_s_{law}{tag}": first})
    return {"value": min(out["ratio_lqr"], out["ratio_smc"]), "unit": "throughput ratio", "goal": 100.0,
            **out, "points": n_batch}


def table64_wall_s() -> dict:
    """Wall time to regenerate the shipped Table 6.4 study (`table64`) on 2 workers, and
    the share the certificates take (baseline: the same study with certify = false, same run);
    CPU times too (this process and its workers), since the machine's cores are shared."""
    import tempfile

    from wheeliekit.reports.stages import cpu_s
    from wheeliekit.sweeps import run_study
    from wheeliekit.sweeps.shipped import load_shipped
    spec = load_shipped("table64")
    load = _load()
    with tempfile.TemporaryDirectory() as tmp:
        cpu0 = cpu_s()
        summary = run_study(spec, f"{tmp}/t64", workers=2)
        cpu1 = cpu_s()
        simulated_only = run_study(spec.model_copy(update={"certify": False}), f"{tmp}/t64s", workers=2)
        cpu2 = cpu_s()
    return {"value": summary.wall_s, "unit": "s", "goal": 120.0, "points": summary.total,
            "failed": summary.failed, "simulated_only_s": simulated_only.wall_s,
            "with_certificates_vs_simulated_only": summary.wall_s / simulated_only.wall_s,
            "cpu_s": cpu1 - cpu0, "simulated_only_cpu_s": cpu2 - cpu1,
            "cpu_with_certificates_vs_simulated_only": (cpu1 - cpu0) / (cpu2 - cpu1),
            "load_average_at_start": load}


def lmi_dpp_vs_rebuilt(repeat: int = 3) -> dict:
    """The common-P LMIs of a Table 6.4 cell (LQR, Joystick, user mass 80–250 kg, 6 grid systems) over
    a decay-rate bisection's α values, per solve: the package's cached cvxpy problem with DPP
    parameters (control.lmi: compiled once per shape, re-solved with new data) against the plain
    cvxpy script a user would write, the problem rebuilt with constants at every solve; same LMIs,
    same solver (Clarabel). The first solve of the cached problem (with its compilation) is timed
    on its own, and so is loading that compiled problem from the machine's cache (what a later
    process does instead of compiling)."""
    import tempfile
    import warnings

    import cvxpy as cp
    import numpy as np

    from wheeliekit.control import lmi
    from wheeliekit.control.balance_designs import design_balance, plant_params
    from wheeliekit.robustness.certificates import loop_of
    from wheeliekit.robustness.lyapunov import LMI_MARGIN, _common_lyapunov_problem, conditioning

    system = loop_of(design_balance("lqr", "joystick", "derived-fit"), plant_params("derived-fit"))
    systems = np.array([system({"m4": float(m)}) for m in np.linspace(80.0, 250.0, 6)])
    n, alphas = systems.shape[1], [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0]
    data = []
    for a in alphas:
        R = conditioning(systems, a)
        S = R @ systems @ np.linalg.inv(R)
        data.append((a, S, LMI_MARGIN * max(1.0, np.linalg.norm(S, 2, axis=(1, 2)).max())))

    start = time.perf_counter()
    cached = _common_lyapunov_problem(n, len(systems))  # what lmi.cached keeps for this shape
    first = cached.solve({"A": data[0][1], "alpha": data[0][0], "margin": data[0][2]})
    first_s = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp:
        cached.store = Path(tmp) / "common_lyapunov.pkl"
        cached._keep_compiled()
        start = time.perf_counter()
        loaded = lmi._load(Path(tmp) / "common_lyapunov.pkl")
        load_s = time.perf_counter() - start
    assert loaded is not None

    def ours(a, S, margin):
        sol = cached.solve({"A": S, "alpha": a, "margin": margin})
        return float(np.trace(sol.values["P"])) if sol.found else None

    def rebuilt(a, S, margin):
        P = cp.Variable((n, n), symmetric=True)
        cons = [P >> np.eye(n)]
        cons += [A.T @ P + P @ A + 2 * a * P << -margin * np.eye(n) for A in S]
        cons.append(cp.trace(P) <= 1e6)
        prob = cp.Problem(cp.Minimize(cp.trace(P)), cons)
        prob.solve(solver=cp.CLARABEL)
        return prob.value if prob.status.startswith("optimal") else None

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Solution may be inaccurate")
        per_solve, values = {}, {}
        for name, fn in (("ours", ours), ("rebuilt", rebuilt)):
            times = []
            for _ in range(repeat):
                start = time.perf_counter()
                values[name] = [fn(*d) for d in data]
                times.append((time.perf_counter() - start) / len(data))
            per_solve[name] = min(times)
    agree = max(abs(x - y) / abs(x) for x, y in zip(values["ours"], values["rebuilt"]) if x and y)
    same_verdicts = [x is None for x in values["ours"]] == [y is None for y in values["rebuilt"]]
    return {"value": per_solve["ours"] * 1e3, "unit": "ms per solve (cached cvxpy DPP problem, Clarabel)",
            "first_solve_with_compile_s": first_s, "first_status": first.status,
            "load_compiled_from_cache_s": load_s,
            "rebuilt_ms_per_solve": per_solve["rebuilt"] * 1e3,
            "ratio_rebuilt_over_ours": per_solve["rebuilt"] / per_solve["ours"], "solves": len(data),
            "feasible": sum(v is not None for v in values["ours"]), "same_verdicts": same_verdicts,
            "max_rel_objective_difference": agree, "problems_built_in_process": lmi.BUILDS["count"]}


def _load() -> float:
    """The machine's 1-minute load average (2 cores: above 2, others share them)."""
    return float(Path("/proc/loadavg").read_text().split()[0])


def reproduce_wall_s() -> dict:
    """Wall time of `wheeliekit reproduce --workers 2` (a fresh process, as a user runs it), split by
    the stages the command reports (its JSON's stage_s), with each stage's CPU time (stage_cpu_s:
    the process and its workers) and the machine's load when it started."""
    import resource
    import subprocess
    import tempfile
    load = _load()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "wheeliekit", "reproduce", "--out", f"{tmp}/report",
                               "--workers", "2", "--json"], capture_output=True, text=True, check=True)
        wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = json.loads(done.stdout)
    stages = out["stage_s"]
    return {"value": wall, "unit": "s", "goal": 60.0, "stage_s": stages, "stage_cpu_s": out.get("stage_cpu_s"),
            "stages_total_s": sum(stages.values()), "startup_and_exit_s": wall - sum(stages.values()),
            "cpu_s": (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime),
            "load_average_at_start": load}


BENCHMARKS = {"liftoff_ocp_solve_s": liftoff_ocp_solve_s, "sweep_workers_2_vs_1": sweep_workers_2_vs_1,
              "sweep_100k_peak_memory_mb": sweep_100k_peak_memory_mb,
              "batch_vs_solve_ivp": batch_vs_solve_ivp, "table64_wall_s": table64_wall_s,
              "lmi_dpp_vs_rebuilt": lmi_dpp_vs_rebuilt, "reproduce_wall_s": reproduce_wall_s}
BENCHMARKS.update(wheelie_batch_vs_solve_ivp=wheelie_bench.wheelie_batch_vs_solve_ivp,
                  wheelie_population_64k=wheelie_bench.wheelie_population_64k,
                  wheelie_population_64k_no_chunk=wheelie_bench.wheelie_population_64k_no_chunk)
BENCHMARKS.update(robust_tuning_s27=robust_tuning_bench.robust_tuning_s27)
BENCHMARKS.update(liftoff_grid_vs_opti=liftoff_grid_bench.liftoff_grid_vs_opti)
BENCHMARKS.update(cli_liftoff_process=cli_bench.cli_liftoff_process, cli_commands=cli_bench.cli_commands)
BENCHMARKS.update(identify_vs_opti=identify_bench.identify_vs_opti)
BENCHMARKS.update(clinic_fitting=clinic_bench.clinic_fitting)
BENCHMARKS.update(shipped_studies=studies_bench.study_times)
BENCHMARKS.update(study_size_series=sweep_scale_bench.study_size_series,
                  dask_worker_series=sweep_scale_bench.dask_worker_series)


def _short(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_short(v)}" for k, v in value.items()) + "}"
    return str(value)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--only", choices=sorted(BENCHMARKS), help="run one benchmark")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    names = [args.only] if args.only else list(BENCHMARKS)
    results = {name: BENCHMARKS[name]() for name in names}
    if args.json:
        print(json.dumps(results))
    else:
        for name, res in results.items():
            print(name, ", ".join(f"{k} = {_short(v)}" for k, v in res.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
