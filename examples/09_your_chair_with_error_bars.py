"""Your own chair with error bars: raw measurements → a parameter file with standard uncertainties →
the lift-off torque with its standard deviation and a fitting table whose verdicts are probabilities.

    python examples/09_your_chair_with_error_bars.py [OUT]   # default wheeliekit-out/examples/09
"""

import sys
import tomllib
from dataclasses import replace
from pathlib import Path

from wheeliekit.measure.chair import measure, template
from wheeliekit.measure.spec import Measurements
from wheeliekit.reports.fitting_pages import write_fitting
from wheeliekit.robustness.fitting import fitting_table
from wheeliekit.uncertainty import uncertainty_from_tables
from wheeliekit.uncertainty.outcomes import fitting_probabilities, liftoff_torque_uncertainty

out = Path(sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/examples/09")
chair = measure(Measurements.model_validate(tomllib.loads(template())))  # replace with your own readings
params = chair.params.replace(**{"user.stature": 1.83, "user.mass": 82.0, "user.offset": 0.03})
# the chair's measured σ, and the user's offset read to ±1 cm
tables = tomllib.loads(chair.to_toml())
tables["uncertainty"]["user.offset"] = 0.01
unc = uncertainty_from_tables(params, tables, "measured chair")
tau = liftoff_torque_uncertainty(params, unc)["tau_liftoff"]
print(f"τ_nf = {tau['value']:.1f} ± {tau['sd']:.1f} N·m")
table = fitting_table(params, [(1.83, 82.0)], torque_max=60.0, margin=0.05)
table = replace(table, frame=fitting_probabilities(table, params, unc))
print(table.frame[["offset", "tau_liftoff", "tau_liftoff_sd", "p_torque_ok", "p_margin_ok"]].to_string(index=False))
files = write_fitting(table, out)
print("figure:", files["html"])
