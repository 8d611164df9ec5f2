"""A curb: the casters carried over a 10 cm curb from 0.5 m, with a 60 N·m motor: the caster's path
and the torque, drawn on one page.

    python examples/05_curb.py [OUT]                      # default wheeliekit-out/examples/05
"""

import sys
from pathlib import Path

import plotly.graph_objects as go
from plotly.subplots import make_subplots

from wheeliekit.ocp.curb import CurbOptions, CurbProblem
from wheeliekit.params import preset
from wheeliekit.reports.html import Page
from wheeliekit.reports.writers import write_curb

out = Path(sys.argv[1] if len(sys.argv) > 1 else "wheeliekit-out/examples/05")
options = CurbOptions(curb_height=0.10, curb_distance=0.5, torque_max=60.0)
result = CurbProblem(options).solve(preset())
print(f"{result.message}: J = {result.J:.1f} N²·s, peak {result.peak_torque:.1f} N·m")
files = write_curb(result, out)
traj = result.trajectory
fig = make_subplots(rows=2, cols=1, vertical_spacing=0.12)
fig.add_trace(go.Scatter(x=traj["caster_x"], y=traj["caster_bottom"], name="caster's lowest point"),
              row=1, col=1)
fig.add_trace(go.Scatter(x=[-0.6, 0.0, 0.0, 0.6], y=[0.0, 0.0, 0.10, 0.10], name="curb"), row=1, col=1)
fig.add_trace(go.Scatter(x=traj["t"], y=traj["tau"], name="τ [N·m]"), row=2, col=1)
fig.update_xaxes(title_text="caster axle from the curb face [m]", row=1, col=1)
fig.update_xaxes(title_text="t [s]", row=2, col=1)
page = Page("A 10 cm curb from 0.5 m, 60 N·m", result.message).chart("Caster path and motor torque", fig)
print("figure:", page.write(out / "curb.html"))
