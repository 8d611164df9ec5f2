import pytest

from conftest import report
from wheeliekit.models import compose
from wheeliekit.models.liftoff_torque import liftoff_torque_of


def test_table1_geometry_reproduced(nominal_body):
    b = nominal_body
    report("M (user + frame)", 87.7, b.Mc, "1e-9")
    assert b.Mc == pytest.approx(87.7)
    report("dx_cg", 0.107, b.dx_cg, "±1 %")
    assert b.dx_cg == pytest.approx(0.107, rel=0.01)
    lt = liftoff_torque_of(b)
    report("h_cg as printed (axle at hip level)", 0.436, lt.h_cg_hip_level, "±1 %")
    assert lt.h_cg_hip_level == pytest.approx(0.436, rel=0.01)


def test_offset_moves_only_the_axle(nominal):
    a = compose(nominal)
    b = compose(nominal.replace(**{"user.offset": 0.05}))
    assert b.dx_cg - a.dx_cg == pytest.approx(0.05)
    assert (b.h_cg, b.Mc, b.Jc) == (pytest.approx(a.h_cg), a.Mc, pytest.approx(a.Jc))


def test_reading_switches_enter_M11(nominal):
    one = compose(nominal.replace(**{"reading.wheel_mass_count": 1}))
    two = compose(nominal.replace(**{"reading.wheel_inertia_count": 2}))
    assert one.Mr == pytest.approx(2.54) and two.JR == pytest.approx(0.28)
