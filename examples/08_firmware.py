"""The firmware in the loop: the prototype's own appendix-C code (Freerun, PI) compiled and stepped
with its sensors on the empty chair it was tested on, from a small initial tilt. As printed it
falls within 0.1 s (the finding of "The firmware in the loop"; FirmwareReading sets the readings).

    python examples/08_firmware.py [OUT]                  # default wheeliekit-out/examples/08
"""

import sys

from wheeliekit.control.balance_designs import plant_params
from wheeliekit.reports.writers import write_balance_run
from wheeliekit.sim.balance_scenarios import balance_scenario
from wheeliekit.sim.firmware import FirmwareReading, empty_chair, simulate_firmware

out = sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/examples/08"
run = simulate_firmware(empty_chair(plant_params("derived-fit")), balance_scenario("initial-tilt", "freerun"),
                        FirmwareReading("decimal"))
print(f"held: {run.run.stable} ({run.run.reason}); max |θ3| = {run.run.max_abs_theta3:.3f} rad")
print("figure:", write_balance_run(run.run, out)["html"])
