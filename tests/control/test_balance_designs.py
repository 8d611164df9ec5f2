import numpy as np
import pytest

from wheeliekit.control.balance_designs import PLANTS, design_balance
from wheeliekit.control.balance_reproduction import TOLERANCES, thesis_linear_reproduction
from wheeliekit.control.design import augment
from wheeliekit.control.modes import MODES


@pytest.fixture(scope="module")
def reproduction():
    return thesis_linear_reproduction()


QUANTITIES = ["A_d", "B_d", "LQR K", "LQR KI", "LQR closed-loop poles (real part)", "discrete LQR K",
              "discrete LQR KI", "PI placed poles", "SMC surface (scaled to the printed first entry)",
              "SMC equivalent control"]


@pytest.mark.parametrize("quantity", QUANTITIES)
def test_printed_matrix_reproduced_from_printed_A_B(reproduction, quantity):
    rows = reproduction[reproduction["quantity"] == quantity]
    assert len(rows) > 0
    for mode, g in rows.groupby("mode"):
        worst = ((g["ours"] - g["printed"]).abs().max()) / g["printed"].abs().max()
        print(f"{quantity} [{mode}] ({g['where'].iloc[0]}): worst |ours − printed| / max|printed| = "
              f"{worst:.4f}, tolerance {g['tolerance'].iloc[0]}")
        assert g["within"].astype(bool).all(), g[~g["within"].astype(bool)]


def test_pi_freerun_gains_land_on_the_printed_ones(reproduction):
    g = reproduction[(reproduction["quantity"].str.startswith("PI K")) & (reproduction["mode"] == "freerun")]
    assert g["within"].astype(bool).all()


def test_every_tolerance_is_explained():
    assert all(len(why) > 10 for _, why in TOLERANCES.values())


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("mode", list(MODES))
def test_linear_designs_stabilise_their_design_model(plant, mode):
    for controller in ("pi", "lqr"):
        c = design_balance(controller, mode, plant)
        assert (np.real(c.poles) < 0).all()
        d = design_balance(controller, mode, plant, Ts=0.02)
        assert (np.abs(d.poles) < 1).all()


def test_sliding_surfaces_are_stable_and_reach(nominal_mode="indoor"):
    for mode in MODES:
        s = design_balance("smc", mode, "derived")
        assert all(np.real(p) < 0 for p in s.meta["sliding_poles"])
        assert s.SB_sign * s.meta["SB"] > 0  # u_un drives σ to zero: σ̇ = SB·u_un has σ's opposite sign


def test_augmented_system_of_eq_5_4():
    A, B, C = np.eye(2), np.ones((2, 1)), np.array([[1.0, 0.0]])
    Ah, Bh = augment(A, B, C)
    assert Ah.shape == (3, 3) and (Ah[2, :2] == -C).all() and (Bh[2] == 0).all()


def test_unknown_names_list_the_valid_ones():
    from wheeliekit.errors import UnknownNameError
    with pytest.raises(UnknownNameError, match="choose one of: dsmc, lqr, pi, robust, scheduled, smc"):
        design_balance("pid", "indoor")
    with pytest.raises(UnknownNameError, match="freerun, indoor, joystick"):
        design_balance("lqr", "outdoor")
    with pytest.raises(UnknownNameError, match="derived, derived-fit, thesis-linear"):
        design_balance("lqr", "indoor", "thesis")
