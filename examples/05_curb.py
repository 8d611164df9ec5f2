"""A curb: the casters carried over a 10 cm curb from 0.5 m with a 60 N·m motor, and what the paper's
balancing law makes of the end; the page draws the chair over the curb, the casters' path and the
torque, and says what holds and what is not modelled.

    python examples/05_curb.py [OUT]                      # default wheeliekit-out/examples/05
"""

import sys
from pathlib import Path

from wheeliekit.models import compose
from wheeliekit.models.curb_climb import rear_climb_torque_of
from wheeliekit.models.trunk import compose_trunk
from wheeliekit.ocp.curb import CurbOptions, CurbProblem, curb_recovery
from wheeliekit.params import preset
from wheeliekit.reports.writers import write_curb

out = Path(sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/examples/05")
user = preset()
options = CurbOptions(curb_height=0.10, curb_distance=0.5, torque_max=60.0)
result = CurbProblem(options).solve(user)
recovery = curb_recovery(result, user, options.torque_max)
print(f"{result.message}: J = {result.J:.1f} N²·s, peak {result.peak_torque:.1f} N·m; after it: {recovery.reason}")
climb = rear_climb_torque_of(compose(user), options.curb_height)  # quasi-static, for the page [N·m]
files = write_curb(result, out, "the paper's nominal user", compose_trunk(user).points, recovery.to_dict(), climb)
print("figure:", files["html"])
