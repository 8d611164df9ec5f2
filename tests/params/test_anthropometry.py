import numpy as np
import pytest

from wheeliekit.params.anthropometry import seated_user


def test_masses_sum_to_body_mass():
    user = seated_user(1.75, 75.0)
    assert user.mass == pytest.approx(75.0)  # 2·(foot + leg + thigh) + HAT = 1.000 of M


def test_posture_of_appendix_6_1():
    user = seated_user(1.75, 75.0)
    seg = user.segments.set_index("segment")
    H = 1.75
    assert seg.loc["thigh", "length"] == pytest.approx((0.530 - 0.285) * H)
    assert seg.loc["hat", "length"] == pytest.approx((0.818 - 0.530) * H)
    assert seg.loc["hat", "com_y"] == pytest.approx(0.626 * 0.288 * H)  # HAT vertical above hip
    assert seg.loc["thigh", "com_y"] == 0.0  # thighs horizontal
    assert user.shoulder == (0.0, pytest.approx(0.288 * H))


def test_inertia_scales_with_mass_and_stature_squared():
    a, b = seated_user(1.75, 75.0), seated_user(1.75 * 1.1, 75.0 * 2)
    assert b.inertia == pytest.approx(a.inertia * 2 * 1.1 ** 2)
    assert np.allclose(np.array(b.com), np.array(a.com) * 1.1)
