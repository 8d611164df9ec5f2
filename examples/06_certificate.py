"""A certificate: the LQR of the self-balancing chair in Joystick mode, certified over user masses
60–120 kg and heights of the user's centre of mass 0.30–0.45 m (a common Lyapunov matrix).

    python examples/06_certificate.py [OUT]               # default wheeliekit-out/examples/06
"""

import sys

from wheeliekit.reports.certificate_pages import write_certification
from wheeliekit.robustness.certification import certify_balance

out = sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/examples/06"
run = certify_balance("lqr", "joystick", "derived", {"m4": (60.0, 120.0), "l4": (0.30, 0.45)})
row = run.summary()
print(f"certified: {row['certified']}, decay rate α = {row['alpha']:.3f} 1/s, "
      f"±24 V region reach over the box: {row['region_reach_box']:.3f} rad")
files = write_certification(run, out)
print("figure:", files["html"])
