"""`wheeliekit identify` as a process against the plain CasADi Opti script a user would write for the
same fit, at the log lengths users meet: 4 s at 100 Hz (401 rows), 40 s at 100 Hz (4,001) and a
minute at 1 kHz (60,000), measured in the same run, wall time and peak memory of each process.

The baseline is lean: multiple shooting with an RK4 kernel mapped over the samples (the CasADi
documentation's way), the same model function, the same weights (each channel's σ given), and the
parameters entering through the same linearisation of the composition p(θ) = p0 + D·(θ − θ0). It
solves once and prints the estimates: no re-linearisation, no noise re-estimation, no covariance, no
checks — less than the command does. The goal: 60,000 rows in ≤ 60 s and ≤ 1 GB.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

NAMES = ["reading.jc_scale", "user.offset"]
SCALES = {"400 rows (4 s at 100 Hz)": (4.0, 100.0), "4,000 rows (40 s at 100 Hz)": (40.0, 100.0),
          "60,000 rows (60 s at 1 kHz)": (59.999, 1000.0)}
GOAL_60K = {"s": 60.0, "MB": 1000.0}
NOISE = {"phi": 0.004, "dphi": 0.002, "theta": 0.005}  # rad, rad/s, rad: the baseline's given σ

SCRIPT = '''import sys, time
import casadi as ca
import numpy as np

data = np.genfromtxt(sys.argv[1], delimiter=",", names=True)
t, y = data["t"], np.vstack([data["phi"], data["dphi"], data["theta"]])
tau = data["tau"]
f = ca.Function.deserialize({model!r})
p0, D, theta0 = ca.DM({p0!r}), ca.DM({D!r}), np.array({theta0!r})
sigma = np.array({sigma!r})[:, None]
K, dt = t.size, np.diff(t)
n = int(np.ceil(dt.max() / 0.0025 - 1e-9))  # RK4 steps per sample, ≤ 2.5 ms

x, u, p, h = ca.SX.sym("x", 4), ca.SX.sym("u"), ca.SX.sym("p", p0.numel()), ca.SX.sym("h")
rhs = lambda x, u: f(x, u, p, ca.DM.zeros(2))
y_ = x
for _ in range(n):
    k1 = rhs(y_, u); k2 = rhs(y_ + h / (2 * n) * k1, u); k3 = rhs(y_ + h / (2 * n) * k2, u)
    k4 = rhs(y_ + h / n * k3, u)
    y_ = y_ + h / (6 * n) * (k1 + 2 * k2 + 2 * k3 + k4)
F = ca.Function("F", [x, u, p, h], [y_]).map(K - 1)

opti = ca.Opti()
X = opti.variable(4, K)
theta = opti.variable(len(theta0))
params = p0 + ca.mtimes(D, theta - theta0)
opti.subject_to(X[:, 1:] == F(X[:, :-1], ca.DM(tau[:-1]).T, params, ca.DM(dt).T))
opti.minimize(0.5 * ca.sumsqr((X[:3, :] - y) / sigma))
guess = np.zeros((4, K)); guess[:3] = y; guess[3] = np.gradient(y[2], t)
opti.set_initial(X, guess)
opti.set_initial(theta, theta0)
opti.solver("ipopt", {{"print_time": False}}, {{"print_level": 0, "sb": "yes", "tol": 1e-10}})
sol = opti.solve()
print(" ".join(str(v) for v in np.atleast_1d(sol.value(theta))))
'''


def write_script(path: Path) -> Path:
    """The baseline Opti script, with the nominal chair's model, p0 and D written in; returns the path."""
    from wheeliekit.identify.models import wheelie_model
    from wheeliekit.models.wheelie import phase2
    from wheeliekit.params import preset

    params, model = preset(), wheelie_model()
    theta0 = [model.value(params, n) for n in NAMES]
    p, D = model.jacobian(params, NAMES, theta0)
    n_body = phase2().numel_in(2)
    path.write_text(SCRIPT.format(model=phase2().serialize(), p0=[float(v) for v in p[:n_body]],
                                  D=D[:n_body].tolist(), theta0=theta0, sigma=[NOISE[c] for c in ("phi", "dphi", "theta")]))
    return path


def _measured(argv: list[str], cwd: str, timeout: float = 900.0) -> dict:
    """Wall time [s], peak memory [MB] (the process's maxrss) and stdout of ``argv`` run in ``cwd``."""
    wrapper = ("import resource, subprocess, sys; done = subprocess.run(sys.argv[1:], capture_output=True, "
               "text=True); print(done.returncode); print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss); "
               "print(done.stdout[-2000:]); sys.stderr.write(done.stderr[-2000:])")
    start = time.perf_counter()
    try:
        done = subprocess.run([sys.executable, "-c", wrapper, *argv], cwd=cwd, capture_output=True, text=True,
                              timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"s": None, "MB": None, "returncode": None, "note": f"did not finish in {timeout:g} s"}
    wall = time.perf_counter() - start
    code, rss, *out = done.stdout.split("\n", 2)
    return {"s": wall, "MB": int(rss) / 1024.0, "returncode": int(code), "stdout": out[0] if out else ""}


def identify_vs_opti() -> dict:
    """Per log length: the command's and the Opti script's wall time and peak memory, their ratios
    (baseline over ours), and whether the 60,000-row goal is met."""
    program = [sys.executable, "-m", "wheeliekit"]
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        script = write_script(Path(tmp) / "opti_identify.py")
        for label, (duration, rate) in SCALES.items():
            log = Path(tmp) / f"trial-{rate:g}-{duration:g}.csv"
            subprocess.run([*program, "trial", str(log), "--duration", str(duration), "--rate", str(rate), "--json"],
                           check=True, capture_output=True)
            ours = _measured([*program, "identify", "--log", str(log), "--estimate", ",".join(NAMES), "--json"], tmp)
            estimates = json.loads(ours.pop("stdout"))["estimates"] if ours["returncode"] == 0 else {}
            baseline = _measured([sys.executable, str(script), str(log)], tmp)
            row = {"rows": sum(1 for _ in log.open()) - 1, "ours_s": ours["s"], "ours_MB": ours["MB"],
                   "estimates": {n: [e["value"], e["se"]] for n, e in estimates.items()},
                   "baseline_s": baseline["s"], "baseline_MB": baseline["MB"],
                   "baseline_estimates": baseline.get("stdout", "").strip(),
                   "baseline_note": baseline.get("note", "")}
            if ours["s"] and baseline["s"]:
                row["ratio_time_baseline_over_ours"] = baseline["s"] / ours["s"]
                row["ratio_memory_baseline_over_ours"] = baseline["MB"] / ours["MB"]
            out[label] = row
    big = out["60,000 rows (60 s at 1 kHz)"]
    return {"value": big["ours_s"], "unit": "s", "goal": GOAL_60K, "scales": out,
            "goal_met": bool(big["ours_s"] and big["ours_s"] <= GOAL_60K["s"] and big["ours_MB"] <= GOAL_60K["MB"])}


if __name__ == "__main__":
    print(json.dumps(identify_vs_opti(), indent=1))
