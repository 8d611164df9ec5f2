import numpy as np
import pytest

from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.robustness.balance_limits import limit_rows
from wheeliekit.robustness.certificates import certify_box
from wheeliekit.sim.balance import simulate_balance
from wheeliekit.sim.balance_scenarios import balance_scenario

BASE = plant_params("derived-fit")


@pytest.mark.parametrize("mode", ["freerun", "indoor", "joystick"])
def test_robust_design_holds_every_vertex_user(mode):
    c = design_balance("robust", mode, "derived-fit")
    assert np.allclose(c.K[0, [0, 2, 3] if mode != "freerun" else [1, 2]],
                       c.K[1, [0, 2, 3] if mode != "freerun" else [1, 2]], rtol=1e-2)  # symmetric motors
    for m4 in (60.0, 140.0):
        run = simulate_balance(BASE.model_copy(update={"m4": m4}), c, balance_scenario("initial-tilt", mode))
        assert run.stable, (m4, run.reason)


def test_scheduled_gains_interpolate_lqr_designs():
    s = design_balance("scheduled", "joystick", "derived-fit")
    nominal = design_balance("lqr", "joystick", "derived-fit")
    K80, _ = s.gains_at(80.0)
    assert np.allclose(K80, nominal.K, rtol=0.03)  # 80 kg sits between two grid masses
    run = simulate_balance(BASE.model_copy(update={"m4": 200.0}), s.at(200.0),
                           balance_scenario("initial-tilt", "joystick"))
    assert run.stable, run.reason


def test_robust_and_scheduled_gain_user_mass_against_lqr():
    """Table 6.4, Joystick condition 3: scheduling extends the stable user mass beyond LQR's; the
    robust law, designed for 60–140 kg, holds LQR's (213.2 against 214.0 kg)."""
    from wheeliekit.robustness.certificates import certified_parameter_limit
    limits, certified = {}, {}
    for name in ("lqr", "robust", "scheduled"):
        law = design_balance(name, "joystick", "derived-fit")
        row = limit_rows("6.4", law, "joystick", BASE, cells={("3", "user_mass")})[0]
        limits[name] = row["limit"]
        # the table searches the certificate only up to the allowed 250 kg, and all three reach it
        assert (row["certified"], row["certified_censored"]) == (250.0, "upper"), row
        certified[name] = certified_parameter_limit(law, BASE, "m4", 2500.0)  # the model, beyond 250 kg
    print("user-mass limits, Joystick condition 3 (kg): simulated", limits, "certified up to 2500 kg", certified)
    assert limits["robust"] > 0.99 * limits["lqr"] and limits["scheduled"] > 1.2 * limits["lqr"]
    # certified (common P over [80 kg, m]): scheduling more than doubles LQR's; the robust law,
    # designed for 60–140 kg, gives some of it up beyond its box
    assert certified["scheduled"] > 1.5 * certified["lqr"] > certified["lqr"] > certified["robust"] > 140.0


def test_robust_controller_is_certified_over_its_design_box():
    c = design_balance("robust", "indoor", "derived-fit")
    cert = certify_box(c, BASE, {"m4": (60.0, 140.0), "l4": (0.3, 0.45)}, points=3, iterations=4)
    assert cert.certified and cert.verify()
