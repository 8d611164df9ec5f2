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


BENCHMARKS = {"liftoff_ocp_solve_s": liftoff_ocp_solve_s}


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
            print(name, ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                                  for k, v in res.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
