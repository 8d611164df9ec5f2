import pytest

from wheeliekit.reports.verdicts import TOLERANCES  # the reproduction table's, too

from conftest import report
from wheeliekit.models.liftoff_torque import liftoff_torque, liftoff_torque_map


def test_nominal_liftoff_torque_and_acceleration_beside_table1(nominal):
    lt = liftoff_torque(nominal)
    report("tau_nf", 45.1, lt.tau_liftoff, "±1 %")
    report("x_nf", 1.57, lt.accel_liftoff, "±1 %")
    assert lt.tau_liftoff == pytest.approx(45.1, rel=TOLERANCES["tau_liftoff"].rel)
    assert lt.accel_liftoff == pytest.approx(1.57, rel=TOLERANCES["accel_liftoff"].rel)
    table = lt.beside_table1().set_index("quantity")
    assert table.loc["tau_liftoff", "published"] == 45.1


def test_map_sensitivity_beside_seed(nominal):
    m = liftoff_torque_map(nominal, statures=[1.60, 1.75, 1.90], offsets=[-0.05, 0.05, 0.15])
    per5 = m.torque_per_offset(0.05)
    report("tau_nf per +5 cm offset", 20.0, per5, "±15 % ('≈ 20 N·m')")
    assert per5 == pytest.approx(20.0, rel=TOLERANCES["tau_liftoff per +5 cm offset"].rel)
    grid = m.grid()
    assert grid.shape == (3, 3)
    assert (grid.diff(axis=1).dropna(axis=1) > 0).all().all()  # more offset, more torque
    assert (grid.diff(axis=0).dropna() > 0).all().all()  # taller (heavier at BMI 25), more torque
    assert m.frame["mass"].iloc[0] == pytest.approx(25 * 1.6 ** 2)
