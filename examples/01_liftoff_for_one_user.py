"""A lift-off for one user: the minimum-effort pattern for an 82 kg, 1.83 m user sitting 3 cm ahead
of the rear axle, with a 70 N·m motor; its page animates the chair.

    python examples/01_liftoff_for_one_user.py [OUT]      # default wheeliekit-out/examples/01
"""

import sys

from wheeliekit.models.liftoff_torque import liftoff_torque
from wheeliekit.models.trunk import compose_trunk
from wheeliekit.ocp import solve_liftoff
from wheeliekit.params import preset
from wheeliekit.reports.writers import write_liftoff

out = sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/examples/01"
me = preset().replace(**{"user.mass": 82.0, "user.stature": 1.83, "user.offset": 0.03})
print(f"lift-off torque τ_nf = {liftoff_torque(me).tau_liftoff:.1f} N·m (eq 62)")
result = solve_liftoff(me, {"torque_max": 70.0})
print(f"J = {result.J:.1f} N²·s, peak {result.peak_torque:.1f} N·m, tf = {result.t_final:.2f} s")
files = write_liftoff(result, out, drawing=compose_trunk(me).points, params=me)
print("figure:", files["html"])
