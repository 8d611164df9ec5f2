"""Every shipped study run whole as a user runs it: ``wheeliekit sweep run NAME --out DIR`` as a process
(the default workers: every core), its wall time, points and points/s, and the machine's load when it
started. The time each shipped study's comment states is this benchmark's (``study_times``).

``python benchmarks/studies_bench.py [NAME ...] [--json FILE]`` runs the named studies (default all)
and writes the JSON; ``benchmarks/run.py --only shipped_studies`` runs them all.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cli_bench import ENV, _program

from wheeliekit.sweeps.shipped import shipped_names


def study_time(name: str) -> dict:
    """One shipped study ``name`` run whole in a fresh process from an empty folder: wall [s], exit
    code, points (from its summary), points/s and the 1-minute load average at its start."""
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        done = subprocess.run([*_program(), "sweep", "run", name, "--out", "study", "--json"], cwd=tmp,
                              capture_output=True, text=True, env=ENV)
        wall = time.perf_counter() - start
    points = None
    if done.returncode == 0:
        try:
            points = json.loads(done.stdout).get("total")
        except json.JSONDecodeError:
            points = None
    return {"wall_s": round(wall, 2), "exit_code": done.returncode, "points": points,
            "points_per_s": round(points / wall, 2) if points else None, "load_average_at_start": load,
            "stderr_tail": done.stderr.strip().splitlines()[-1:] if done.returncode else []}


def study_times(names: list[str] | None = None) -> dict:
    """Every shipped study's ``study_time`` (``names``: a subset), with the total wall time [s]."""
    rows = {}
    for name in names or shipped_names():
        rows[name] = study_time(name)
        print(f"{name}: {rows[name]['wall_s']} s (exit {rows[name]['exit_code']})", file=sys.stderr, flush=True)
    return {"value": round(sum(r["wall_s"] for r in rows.values()), 1), "unit": "s (all studies, one after another)",
            "studies": rows, "cores": os.cpu_count()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("names", nargs="*", help="shipped studies (default: all)")
    parser.add_argument("--json", type=Path, help="write the results to this file")
    args = parser.parse_args(argv)
    result = study_times(args.names or None)
    text = json.dumps(result, indent=1)
    if args.json:
        args.json.write_text(text + "\n")
    print(text)
    return 0 if all(r["exit_code"] == 0 for r in result["studies"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
