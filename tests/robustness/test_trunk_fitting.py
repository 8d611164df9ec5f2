"""The static trunk lean (eqs 42, 62 with the trunk held) and its table."""

import numpy as np
import pytest

from wheeliekit.models.liftoff_torque import liftoff_torque
from wheeliekit.robustness.trunk_fitting import lean_liftoff_torque, lean_torque_table


def test_upright_trunk_is_todays_liftoff_torque(nominal):
    lean = lean_liftoff_torque(nominal, 0.0)
    assert lean.tau_liftoff == pytest.approx(liftoff_torque(nominal).tau_liftoff, rel=1e-12)
    assert lean.tau_change == 0.0


def test_leaning_back_10_degrees(nominal):
    """Nominal user: 45.15 → 31.83 N·m (the HAT's centre of mass 5.5 cm back, 58 % of the mass);
    holding the lean at lift-off takes ≈ 45 N·m at the hip (gravity and the forward acceleration)."""
    lean = lean_liftoff_torque(nominal, -np.radians(10))
    print(f"lean back 10°: τ_nf {lean.tau_upright:.2f} → {lean.tau_liftoff:.2f} N·m, hold {lean.hold_torque:.1f} N·m")
    assert lean.tau_change == pytest.approx(-13.32, abs=0.01)
    assert 40.0 < lean.hold_torque < 50.0


def test_lean_table_is_monotone_and_per_offset(nominal):
    table = lean_torque_table(nominal, offsets=[0.0, 0.05])
    for _, g in table.frame.groupby("offset"):
        assert np.all(np.diff(g["tau_liftoff"].to_numpy()) > 0)  # more forward, more torque
        assert g.loc[g["psi"] == 0.0, "tau_change"].item() == 0.0
    assert table.change_at(-np.radians(10), 0.05) == pytest.approx(-13.23, abs=0.01)


def test_the_design_table_on_two_processes_is_the_one_on_one(nominal):
    from wheeliekit.robustness.trunk_fitting import trunk_design_table

    args = (nominal, [(1.75, 75.0)], [0.0, 50.0], [-0.05, 0.05, 0.1])
    options = {"nodes": 20, "nodes_phase1": 8}
    ticks = []
    one = trunk_design_table(*args, options=options).frame
    two = trunk_design_table(*args, options=options, workers=2, progress=lambda i, n: ticks.append((i, n))).frame
    assert ticks == [(2, 3), (3, 3)]
    assert list(one.columns) == list(two.columns) and len(one) == len(two) == 6
    assert (one["success"] == two["success"]).all()
    numbers = one.select_dtypes("number").columns
    assert np.allclose(one[numbers].to_numpy(float), two[numbers].to_numpy(float), rtol=1e-6, atol=1e-9,
                       equal_nan=True)
