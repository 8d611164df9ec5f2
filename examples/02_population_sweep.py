"""A population sweep: the paper's closed-loop scenario (§5.3) for 4,096 users sampled over mass,
stature and offset, in batch calls, committed to SQLite and exported with its results page.

    python examples/02_population_sweep.py [OUT]          # default wheeliekit-out/examples/02
"""

import sys
import tempfile
from pathlib import Path

from wheeliekit.reports.sweep_pages import export_study
from wheeliekit.sweeps import load_spec, run_study

STUDY = """
[study]
name = "my-population"
plant = "wheelie"
task = "scenario"
controllers = ["paper"]
scenario = "seed000"

[sampling]
method = "sobol"
n = 4096
seed = 1
ranges = { "user.mass" = [50.0, 110.0], "user.stature" = [1.50, 2.00], "user.offset" = [-0.05, 0.12] }
"""

out = Path(sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/examples/02")
with tempfile.TemporaryDirectory() as tmp:
    spec_file = Path(tmp) / "my-population.toml"
    spec_file.write_text(STUDY)
    spec = load_spec(spec_file)
run = run_study(spec, out, workers=2, resume=True)  # a second run finds every point done
files = export_study(out)
print(f"{run.done} users simulated; figure:", files["html"])
