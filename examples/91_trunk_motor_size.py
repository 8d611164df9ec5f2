"""The README's trunk numbers, recomputed: how much a trunk motion lowers the nominal user's motor
torque and effort, for a range of hip-torque capacities and rate bounds (about 12 min on 2 cores).

    python examples/91_trunk_motor_size.py [OUT]    # default wheeliekit-out/trunk
"""

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from wheeliekit.ocp.trunk_liftoff import TrunkLiftoffOptions, TrunkLiftoffProblem, solve_trunk_liftoff
from wheeliekit.params import preset
from wheeliekit.reports.tables import write_table
from wheeliekit.reports.trunk_pages import write_trunk_fitting
from wheeliekit.robustness.trunk_fitting import (DESIGN_COLUMNS, LEAN_COLUMNS, lean_torque_table,
                                                 trunk_design_table)

out = Path(sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/trunk")
out.mkdir(parents=True, exist_ok=True)
pd.set_option("display.width", 220)
nominal = preset("agile2009-nominal")
user = [(1.75, 75.0)]
hips = [0, 10, 25, 50, 75, 100, 150]
shown = ["hip_torque_max", "J", "peak_torque", "peak_hip_torque", "trunk_start_s", "psi_min_used",
         "psi_max_used", "J_rigid", "peak_rigid", "J_change", "peak_change"]

lean = lean_torque_table(nominal, np.radians([-20, -15, -10, -5, 0, 5, 10]), offsets=[0.0, 0.05])
write_table(lean.frame, out / "lean.csv", LEAN_COLUMNS)
print("static: trunk held leaned (eqs 42, 62)\n", lean.frame.round(3).to_string(index=False))

runs = {  # name: (limits, options)
    "effort, backrest at 0": ({"psi_min": 0.0}, {}),
    "peak, backrest at 0": ({"psi_min": 0.0}, {"objective": "peak"}),
    "effort, backrest reclined 10°": ({"psi_min": -np.radians(10)}, {}),
}
for name, (limits, options) in runs.items():
    start = time.perf_counter()
    table = trunk_design_table(nominal, user, hips, [0.0], limits=limits, options=options,
                               objective=options.get("objective", "effort"))
    slug = name.replace(", ", "_").replace(" ", "-").replace("°", "deg")
    write_table(table.frame, out / f"{slug}.csv", DESIGN_COLUMNS)
    print(f"\n{name} ({time.perf_counter() - start:.0f} s)\n", table.frame[shown].round(3).to_string(index=False))

print("\nsensitivity at |τ_h| ≤ 50 N·m (effort, backrest at 0)")
for label, limits, options in (("as above", {}, {}), ("HAT takes the calibrated inertia", {"hat_inertia_share": 1.0}, {}),
                               ("hip weight 0.1", {}, {"hip_weight": 0.1}), ("N = 200, phase 1: 60", {},
                                                                              {"nodes": 200, "nodes_phase1": 60}),
                               ("|ψ̇| ≤ 2 rad/s", {"psi_rate_max": 2.0}, {}), ("phase 1 ≤ 0.5 s", {}, {"lead_max": 0.5})):
    r = trunk_design_table(nominal, user, [50], [0.0], limits=limits, options=options).frame.iloc[0]
    print(f"  {label:34s} J {r.J:8.1f}  peak {r.peak_torque:6.1f}  start {r.trunk_start_s:5.2f} s  "
          f"(locked J {r.J_rigid:.1f}, peak {r.peak_rigid:.1f})")

print("\nthe hip torque's rate bound at |τ_h| ≤ 50 N·m (effort): the full range and the backrest's cushion alone")
rates = [None, 1000, 500, 250, 100, 50]
problem = TrunkLiftoffProblem(TrunkLiftoffOptions())
locked = solve_trunk_liftoff(nominal, options={"locked": True})
for label, limits in (("range 0:0.52", {}), ("cushion only, range 0:0.01", {"psi_max": 0.01})):
    starts = {rate: [locked] for rate in rates}
    for _ in range(2):  # a non-convex problem: each bound from the locked answer and its neighbours'
        solved = {}
        for i, rate in enumerate(rates):
            tries = [problem.solve(nominal, {**limits, "hip_torque_max": 50.0, "hip_rate_max": rate}, warm_start=w)
                     for w in starts[rate]]
            solved[rate] = min((t for t in tries if t.success), key=lambda t: t.J)
            if i + 1 < len(rates):
                starts[rates[i + 1]].append(solved[rate])
        for i, rate in enumerate(rates):
            starts[rate] = [solved[rate]] + ([solved[rates[i + 1]]] if i + 1 < len(rates) else [])
    for rate in rates:
        r = solved[rate]
        print(f"  {label:28s} |dτ_h/dt| ≤ {rate or 'free':>5} N·m/s: J {r.J:7.1f}  peak {r.peak_torque:5.1f}  "
              f"J_hip {r.J_hip:7.1f}  hip work {r.hip_work:5.2f} J  peak rate {r.peak_hip_rate:6.0f}  "
              f"start {r.trunk_start_s:5.2f} s")

print("\nthe user's effort's weight at |τ_h| ≤ 50 N·m (effort, rate bound as assumed)")
for weight in (0.01, 0.1, 1.0):
    r = trunk_design_table(nominal, user, [50], [0.0], options={"hip_weight": weight}).frame.iloc[0]
    print(f"  hip weight {weight:5.2f}: J {r.J:7.1f}  peak {r.peak_torque:5.1f}  J_hip {r.J_hip:7.1f}  "
          f"hip work {r.hip_work:5.2f} J")

start = time.perf_counter()
design = trunk_design_table(nominal, user, [0, 25, 50, 100], [-0.05, 0.0, 0.05, 0.10],
                            torque_max=60.0, options={"nodes": 50, "nodes_phase1": 20})
write_trunk_fitting(design, out)
print(f"\nmotor size, peak torque [N·m] (N = 50; {time.perf_counter() - start:.0f} s)\n",
      design.motor_sizes().round(2).to_string(index=False))
