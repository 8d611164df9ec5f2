"""Robust gains: one state-feedback K for every user of a box (mass 60–90 kg, stature 1.60–1.90 m),
tuned by optimal control over 9 users, beside each user's own K and the paper's.

    python examples/04_robust_gains.py [OUT]              # default wheeliekit-out/examples/04
"""

import sys

from wheeliekit.ocp.robust_tuning import robust_tune
from wheeliekit.reports.robust_pages import write_robust_tuning

out = sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/examples/04"
result = robust_tune({"user.mass": (60.0, 90.0), "user.stature": (1.60, 1.90)}, 9, "mean")
print("K =", [round(float(k), 3) for k in result.K], f"regret max {result.regret_max:.2f} %")
files = write_robust_tuning(result, out)
print("figure:", files["page"])
