"""A fitting table: which shoulder–axle offsets keep the lift-off within a 60 N·m motor for a user,
with a 0.05 m rearward margin and a chair that does not tip back at rest on a 1:12 ramp (the default
tipping criterion, 4.76° + 1°); one heat map per criterion and one per tipping angle. (A 1:12 ramp held
both ways in a wheelie, min_ramp=4.8, leaves no offset with the paper's gains: their speed error on a
slope is outside the ±10 % band.)

    python examples/03_fitting_table.py [OUT]             # default wheeliekit-out/examples/03
"""

import sys

from wheeliekit.params import preset
from wheeliekit.reports.fitting_pages import write_fitting
from wheeliekit.robustness.fitting import fitting_table

out = sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/examples/03"
table = fitting_table(preset(), [(1.83, 82.0)], torque_max=60.0, margin=0.05)
print(table.ranges.to_string(index=False))
files = write_fitting(table, out)
print("figure:", files["html"])
