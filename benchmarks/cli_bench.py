"""Whole commands as processes against the plain CasADi Opti script P, measured in the same run.

Each command runs as a user types it, in a fresh process from an empty folder (its default outputs
land there), median of ``repeat`` runs; P is ``opti_script.py``'s script of the nominal lift-off,
run the same way. A command's goal is a fraction of P (``liftoff --json`` ≤ P/3, ...).
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from opti_script import write_script

# label: (arguments, goal as a multiple of P)
COMMANDS = {
    "liftoff --json": (["liftoff", "--json"], 1 / 3),
    "liftoff --out DIR": (["liftoff", "--out", "lo"], 1 / 2),
    "liftoff --model trunk --json": (["liftoff", "--model", "trunk", "--json"], 1 / 2),
    "tune --json": (["tune", "--json"], 1 / 2),
    "simulate wheelie --json": (["simulate", "wheelie", "--json"], 1 / 2),
    "simulate balance --json": (["simulate", "balance", "--json"], 1 / 2),
    "fitting": (["fitting"], 1.0),
    "tune --users (S = 27)": (["tune", "--users", "user.mass=60:90", "--users", "user.stature=1.6:1.9",
                               "--users", "user.offset=-0.02:0.04", "--json"], 2.0),
    "fitting --trunk": (["fitting", "--trunk"], 5.0),
    "liftoff-torque --json": (["liftoff-torque", "--json"], 1 / 2),
    "stability --json": (["stability", "--json"], 1 / 2),
    "simulate wheelie --scenario ramp --slope 0.0831 --json": (["simulate", "wheelie", "--scenario", "ramp", "--slope",
                                                              "0.0831", "--json"], 1 / 2),
    # a clinic's day: five users with curbs and ramps (CLINIC_FILE is written for the run); its goal is
    # 60 s on 2 cores, clinic_bench's, not a multiple of P
    "fitting --users clinic --ramp 4.8 --curb 0.10": (["fitting", "--users", "CLINIC_FILE", "--torque-max", "60",
                                                      "--ramp", "4.8", "--curb", "0.10"], None),
    "sweep run quick": (["sweep", "run", "quick", "--out", "study"], None),
}
SLOW_S = 20.0  # a command slower than this on its first run is timed once (its median would take minutes)


def _program() -> list[str]:
    """The installed console script beside this interpreter, else ``python -m wheeliekit``."""
    script = Path(sys.executable).with_name("wheeliekit")
    return [str(script)] if script.exists() else [sys.executable, "-m", "wheeliekit"]


# as an installed program runs: with its bytecode cached (pip compiles it at install; a machine that
# sets PYTHONDONTWRITEBYTECODE would otherwise recompile every module of every run)
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def _timed(argv: list[str], repeat: int) -> dict:
    """Median wall time [s] of ``argv`` over ``repeat`` runs, each in a fresh empty folder, after one
    untimed run (bytecode and the machine cache's compiled kernels in place, as for a user's second
    command)."""
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(argv, cwd=tmp, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
    times, code = [], 0
    for i in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            done = subprocess.run(argv, cwd=tmp, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
            times.append(time.perf_counter() - start)
            code = code or done.returncode
        if i == 0 and times[0] > SLOW_S:
            break
    return {"median_s": statistics.median(times), "runs": len(times), "exit_code": code}


def plain_script_s(repeat: int = 5) -> dict:
    """P: the plain Opti script of the nominal lift-off as a process (median of ``repeat``)."""
    with tempfile.TemporaryDirectory() as tmp:
        script = write_script(Path(tmp) / "liftoff_opti.py")
        return _timed([sys.executable, str(script)], repeat)


def start_up_breakdown(args: list[str], top: int = 12) -> dict:
    """Where a command's process spends its start: ``python -X importtime`` of ``args`` (the total
    import time and the ``top`` packages by their own cumulative import time [s], what they import
    included, so a package inside another counts in both) and a cProfile of
    the whole run (the ``top`` functions by cumulative time [s])."""
    import pstats

    with tempfile.TemporaryDirectory() as tmp:
        done = subprocess.run([sys.executable, "-X", "importtime", "-m", "wheeliekit", *args], cwd=tmp,
                              capture_output=True, text=True, env=ENV)
        packages, total = {}, 0.0
        for line in done.stderr.splitlines():
            if not line.startswith("import time:") or "cumulative" in line:
                continue
            _, cumulative, name = line.removeprefix("import time:").split("|")
            if not name[1:].startswith(" "):  # a top-level import: no indent after "| "
                total += int(cumulative) / 1e6
            if "." not in name.strip():  # a package's own import, with everything it imports
                packages[name.strip()] = int(cumulative) / 1e6
        profile = Path(tmp) / "run.prof"
        subprocess.run([sys.executable, "-m", "cProfile", "-o", str(profile), "-m", "wheeliekit", *args], cwd=tmp,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
        stats = pstats.Stats(str(profile))
        rows = sorted(stats.stats.items(), key=lambda kv: kv[1][3], reverse=True)[:top]
        functions = {f"{Path(f).name}:{line}({fn})": round(v[3], 4) for (f, line, fn), v in rows}
    ranked = dict(sorted(packages.items(), key=lambda kv: kv[1], reverse=True)[:top])
    return {"import_s": total, "package_imports_s": {k: round(v, 4) for k, v in ranked.items()},
            "profile_cumulative_s": functions}


def cli_liftoff_process(repeat: int = 5) -> dict:
    """`wheeliekit liftoff --json` as a process against P, the plain Opti script (goal ≤ P/3), with
    its start-up breakdown (start_up_breakdown)."""
    plain = plain_script_s(repeat)
    ours = _timed([*_program(), "liftoff", "--json"], repeat)
    return {"value": ours["median_s"], "unit": "s", "plain_script_s": plain["median_s"],
            "ratio_plain_over_ours": plain["median_s"] / ours["median_s"], "goal_ratio": 3.0,
            "exit_code": ours["exit_code"], "repeat": repeat, "load_average": os.getloadavg()[0],
            "start_up": start_up_breakdown(["liftoff", "--json"])}


def cli_commands(repeat: int = 5) -> dict:
    """Every everyday command as a process, each against P measured in this run: the ratio
    command / P beside its goal (≤ 1/3, 1/2, 1, 2 or 5 P; the clinic table and the quick study, whose goal
    is 60 s, goal_over_P None)."""
    from clinic_bench import CLINIC, GOAL_S

    program = _program()
    plain = plain_script_s(repeat)["median_s"]
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        clinic = Path(tmp) / "clinic.csv"
        clinic.write_text("stature,mass\n" + "".join(f"{h},{m}\n" for h, m in CLINIC))
        for label, (args, goal) in COMMANDS.items():
            ours = _timed([*program, *(str(clinic) if a == "CLINIC_FILE" else a for a in args)], repeat)
            met = ours["median_s"] <= (goal * plain if goal is not None else GOAL_S)
            rows[label] = {**ours, "over_P": ours["median_s"] / plain, "goal_over_P": goal, "met": met}
    return {"value": sum(r["met"] for r in rows.values()), "unit": f"of {len(rows)} commands within their goal",
            "plain_script_s": plain, "commands": rows, "program": " ".join(program[-1:]),
            "python": shutil.which("python") or sys.executable, "load_average": os.getloadavg()[0]}
