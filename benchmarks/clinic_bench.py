"""A clinic's fitting day: five users' table with curbs and ramps, as a process the way a clinician
types it, against the same table with the curb limits by the bisections alone (the search it replaces),
computed in the same run; and the answers of the two compared."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLINIC = [(1.55, 50.0), (1.70, 68.0), (1.62, 58.0), (1.90, 95.0), (1.75, 110.0)]  # (stature m, mass kg)
ARGS = ["--torque-max", "60", "--ramp", "4.8", "--curb", "0.10"]
GOAL_S = 60.0


def clinic_fitting() -> dict:
    """`wheeliekit fitting --users clinic.csv --torque-max 60 --ramp 4.8 --curb 0.10` as a process (its
    default workers), then the same table in-process by the bisections on one core
    (``fitting_table(curb_frontier=False)``), as a user of the previous release had it. Reports both
    wall times [s], the ratio, and the largest difference of the curb and ramp columns [m, °]."""
    import pandas as pd

    from wheeliekit.params import preset
    from wheeliekit.robustness.fitting import fitting_table

    with tempfile.TemporaryDirectory() as tmp:
        users = Path(tmp) / "clinic.csv"
        users.write_text("stature,mass\n" + "".join(f"{h},{m}\n" for h, m in CLINIC))
        load = os.getloadavg()[0]
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "wheeliekit", "fitting", "--users", str(users), *ARGS,
                               "--out", "out"], cwd=tmp, capture_output=True, text=True)
        ours_s = time.perf_counter() - start
        ours = pd.read_csv(Path(tmp) / "out" / "fitting.csv")
    start = time.perf_counter()
    old = fitting_table(preset(), CLINIC, 60.0, 0.05, min_ramp=4.8, min_curb=0.10, workers=1,
                        curb_frontier=False).frame
    old_s = time.perf_counter() - start
    diff = {c: float((ours[c] - old[c]).abs().max()) for c in ("casters_over_m", "max_curb_m", "max_ramp_deg")}
    return {"value": ours_s, "unit": "s", "goal_s": GOAL_S, "met": ours_s <= GOAL_S, "exit_code": done.returncode,
            "bisection_in_process_s": old_s, "speed_up": old_s / ours_s, "max_abs_difference": diff,
            "same_ok": bool((ours["ok"].to_numpy() == old["ok"].to_numpy()).all()),
            "rows": len(ours), "load_average_at_start": load}
