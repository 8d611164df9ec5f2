import numpy as np
import pytest

from wheeliekit.control.balance_designs import CONTROLLERS, design_balance, plant_params
from wheeliekit.control.modes import MODES
from wheeliekit.sim.balance import simulate_balance
from wheeliekit.sim.balance_scenarios import SCENARIO_NAMES, balance_scenario


# the sampled sliding mode takes 15 s a mode on 2 cores: an extra (slow), the rest run by default
TILT_CASES = [pytest.param(c, m, Ts, id=f"{c}-{m}-{'discrete' if Ts else 'continuous'}",
                           marks=[pytest.mark.slow] if c == "smc" and Ts else [])
              for c in CONTROLLERS for m in MODES for Ts in (None, 0.02)]


@pytest.mark.parametrize("controller, mode, Ts", TILT_CASES)
def test_every_controller_and_mode_recovers_from_initial_tilt(controller, mode, Ts):
    params = plant_params("derived")
    run = simulate_balance(params, design_balance(controller, mode, "derived", Ts),
                           balance_scenario("initial-tilt", mode))
    print(controller, mode, Ts, run.reason, f"max|V| = {run.max_abs_voltage:.1f} V")
    assert run.stable, run.reason
    assert run.max_abs_voltage <= 24.0 + 1e-9
    assert abs(run.final_state()["theta3"]) < 0.02


def test_thesis_gains_on_the_thesis_fit_model():
    """Designs from the printed A, B hold the chair whose linearisation is eq 4.63."""
    run = simulate_balance(plant_params("derived-fit"), design_balance("lqr", "joystick", "thesis-linear"),
                           balance_scenario("initial-tilt", "joystick"))
    assert run.stable, run.reason


@pytest.mark.parametrize("scenario", [s for s in SCENARIO_NAMES if s != "slopes"])
def test_scenarios_run_and_stay_up_with_lqr_joystick(scenario):
    run = simulate_balance(plant_params("derived"), design_balance("lqr", "joystick"),
                           balance_scenario(scenario, "joystick"))
    assert run.frame["t"].iloc[-1] == pytest.approx(balance_scenario(scenario, "joystick").t_final)
    assert run.max_abs_theta3 < 0.5


def test_slopes_indoor_holds_and_joystick_falls_at_the_motor_limit():
    """At 0.5 m/s a 0.1 rad climb needs 20.2 N·m a wheel; 24 V gives 20.0 N·m there (README)."""
    params = plant_params("derived")
    indoor = simulate_balance(params, design_balance("lqr", "indoor"), balance_scenario("slopes", "indoor"))
    assert indoor.stable, indoor.reason
    joystick = simulate_balance(params, design_balance("lqr", "joystick"), balance_scenario("slopes", "joystick"))
    assert not joystick.stable and joystick.reason.startswith("fall")
    assert joystick.max_abs_voltage == pytest.approx(24.0)


def test_terrain_noise_is_seeded():
    a = balance_scenario("terrain-noise", "indoor", seed=3)
    b = balance_scenario("terrain-noise", "indoor", seed=3)
    c = balance_scenario("terrain-noise", "indoor", seed=4)
    ts = np.linspace(0, 9.9, 50)
    assert [a.terrain_force(t) for t in ts] == [b.terrain_force(t) for t in ts]
    assert [a.terrain_force(t) for t in ts] != [c.terrain_force(t) for t in ts]
    assert np.std([a.terrain_force(t) for t in np.arange(0, 10, 0.1)]) == pytest.approx(10, rel=0.35)


def test_saturation_and_anti_windup_hold_a_big_push():
    from wheeliekit.sim.balance_scenarios import BalanceScenario, Pulses
    sc = BalanceScenario("shove", 8.0, chassis_force=Pulses(((1.0, 0.5, 180.0),)))
    run = simulate_balance(plant_params("derived"), design_balance("lqr", "joystick"), sc)
    assert run.max_abs_voltage == pytest.approx(24.0)  # it saturated
    assert run.stable, run.reason


@pytest.mark.parametrize("Ts", [None, 0.01], ids=["continuous", "discrete"])
def test_fall_reason_and_max_theta3_describe_the_located_event(Ts):
    """The reason's |θ3| and time are the event state's, and max_abs_theta3 includes that state."""
    import re
    run = simulate_balance(plant_params("derived"), design_balance("smc", "joystick", "derived", Ts),
                           balance_scenario("slopes", "joystick"))
    found = re.fullmatch(r"fall: \|θ3\| reached ([\d.]+) rad at t = ([\d.]+) s", run.reason)
    assert not run.stable and found, run.reason
    assert run.max_abs_theta3 >= 0.5 - 1e-9
    assert float(found[1]) == pytest.approx(run.max_abs_theta3, abs=5e-4)
    assert float(found[2]) == pytest.approx(run.frame["t"].iloc[-1], abs=5e-3)
    assert abs(run.final_state()["theta3"]) == run.max_abs_theta3
