"""The README's firmware finding, recomputed: the appendix-C firmware as printed on both empty chairs,
and what each element of its chain costs in the tilt and mass limits (about 5 min a plant).

    python examples/90_firmware_chain_costs.py [OUT]    # default wheeliekit-out/firmware
"""

import sys
from pathlib import Path

import pandas as pd

from wheeliekit.reports.tables import write_table
from wheeliekit.robustness.firmware_limits import (COST_COLUMNS, VERDICT_COLUMNS, chain_costs,
                                                   printed_verdicts)

out = Path(sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/firmware")
out.mkdir(parents=True, exist_ok=True)
pd.set_option("display.width", 200)
pd.set_option("display.max_colwidth", 80)
verdicts = printed_verdicts()
write_table(verdicts, out / "printed_verdicts.csv", VERDICT_COLUMNS)
print(verdicts.to_string(index=False))
for plant in ("derived-fit", "derived"):
    costs = chain_costs(plant)
    write_table(costs, out / f"chain_costs_{plant}.csv", COST_COLUMNS)
    print(costs.round(3).to_string(index=False))
