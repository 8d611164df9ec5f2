"""Every shipped study's comment states how long it takes, and that time is the one the studies
benchmark measured (benchmarks/studies_bench.py, results in benchmarks/results/*-studies.json)."""

import json
import re
from pathlib import Path

from wheeliekit.sweeps.shipped import shipped_names, shipped_text

ROOT = Path(__file__).resolve().parents[2]
TIME_LINE = re.compile(r"^# Time: (?P<wall>[0-9.]+) s whole \((?P<points>\d+) points\) on 2 cores .*"
                       r"\(benchmarks/studies_bench\.py, (?P<date>\d{4}-\d{2}-\d{2})\)\.$", re.M)


def test_every_shipped_study_states_the_time_the_benchmark_measured():
    for name in shipped_names():
        match = TIME_LINE.search(shipped_text(name))
        assert match, f"{name}: no '# Time: … s whole (… points) on 2 cores … (benchmarks/studies_bench.py, DATE).'"
        measured = json.loads((ROOT / "benchmarks" / "results" / f"{match['date']}-studies.json").read_text())
        row = measured["studies"][name]
        assert row["exit_code"] == 0 and row["points"] == int(match["points"]), name
        assert abs(float(match["wall"]) - row["wall_s"]) <= max(0.05, 0.02 * row["wall_s"]), (name, row["wall_s"])
