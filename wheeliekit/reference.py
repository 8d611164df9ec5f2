"""Numbers the seeds publish, for side-by-side comparison (never used as inputs to a computation,
except the calibration target J = 964.3 N²·s, see docs/explanations/readings.md).

Each entry: value, unit, where it is printed (seed 000: the report and its MSI 2016 paper).
``PUBLISHED_KIND`` says how a printed number is meant: a value, a lower or upper bound ("less than
a second"), an approximate value ("about 90 N.m") or one derived from two printed values.
"""

from __future__ import annotations

SEED000_TABLE1 = {
    "M_user_frame": (87.7, "kg", "paper Table 1, M"),
    "dx_cg": (0.107, "m", "paper Table 1, dxcg"),
    "h_cg": (0.436, "m", "paper Table 1, hcg"),
    "accel_liftoff": (1.57, "m/s²", "paper Table 1, xnf"),
    "tau_liftoff": (45.1, "N·m", "paper Table 1, tnf"),
}
SEED000_LIFTOFF = {
    "J": (964.3, "N²·s", "paper §5.2"),
    "peak_torque": (90.0, "N·m", "paper §5.2, 'about 90 N.m' at the start"),
    "rise_time": (1.0, "s", "paper §5.2, 'less than a second'"),
    "t_final": (5.0, "s", "paper §5.2, final conditions reached at 5 s"),
}
SEED000_TORQUE_PER_5CM = (20.0, "N·m", "paper §5.1 / report §3.3.6, '5 cm more offset ≈ +20 N·m'")
PUBLISHED_KIND = {  # key of the entries above → kind; anything not listed is a "value"
    "peak_torque": "approximate",  # 'about 90 N.m'
    "rise_time": "upper-bound",  # 'less than a second': 1.0 s is a bound, not a value
    "tau_liftoff per +5 cm offset": "approximate",  # '≈ +20 N·m'
    "tuned J / open-loop J": "derived",  # 1000.2 / 964.3, two printed values
}
