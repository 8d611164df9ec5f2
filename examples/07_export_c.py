"""C export: the sampled LQR of Freerun mode (20 ms) as C99, compiled and run in the loop against
the Python law on the nonlinear chair (software in the loop); both voltages on one page.

    python examples/07_export_c.py [OUT]                  # default wheeliekit-out/examples/07
"""

import sys
from pathlib import Path

import plotly.graph_objects as go

from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.control.export_c import c_controller
from wheeliekit.reports.html import Page
from wheeliekit.sim.balance_scenarios import balance_scenario
from wheeliekit.sim.sil import sil_check, write_c

out = Path(sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/examples/07")
law = design_balance("lqr", "freerun", "derived", 0.02)
code = c_controller(law)
print("C:", write_c(code, out))
sil = sil_check(law, plant_params("derived"), balance_scenario("initial-tilt", "freerun"), code)
print(f"largest difference between the C and the Python voltage: {sil.max_abs_diff:.2e} V")
trace = sil.trace  # t [s], u_c_1, u_c_2 (the C law), u_py_1, u_py_2 (the Python law) [V]
fig = go.Figure([go.Scatter(x=trace["t"], y=trace[c], name=c) for c in trace.columns if c != "t"])
fig.update_layout(xaxis_title="t [s]", yaxis_title="V")
page = Page("The exported LQR in the loop", f"max |C − Python| = {sil.max_abs_diff:.2e} V")
print("figure:", page.chart("Voltages", fig).write(out / "sil.html"))
