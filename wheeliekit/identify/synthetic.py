"""Synthetic trials with known parameters: what a chair's sensors would log, for testing the
estimator and for trying ``wheeliekit identify`` before recording a trial.

* The wheelie (seed 000): lift-off from rest on four wheels and balance under the paper's gains
  (paper §3.2) at ``rate`` Hz, with a ±``dither`` N·m pseudo-random torque added to excite the chair.
  The plant is integrated exactly (CVODES, rtol 1e-10) over each period with the command held;
  the command is quantised to the 8-bit PWM of the firmware model (steps of torque_max/255) and logged
  as applied; φ is an accelerometer tilt (the MPU-6050's noise and 16-bit register, sim.firmware),
  φ̇ its gyro, θ the wheel's quadrature encoder (400 counts a turn); the law sees the same readings.
* The balancing chair (seed 001): a speed step up and back under the thesis's discrete LQR (Joystick
  mode) in the sampled loop of sim.sampled, logged with the firmware model's encoders (400 counts a
  motor-side turn, the belt's ratio to the wheel) and IMU resolution and noise.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pandas as pd

from wheeliekit.sim.firmware import ACC_LSB, ACC_NOISE, BELT, COUNTS_PER_TURN, GYRO_LSB, GYRO_NOISE

ANGLE_NOISE = ACC_NOISE  # rad: the accelerometer's rms noise in g is its tilt noise in rad at small angles
RATE_NOISE = math.radians(GYRO_NOISE)  # rad/s
ANGLE_STEP = 1.0 / ACC_LSB  # rad per register step (small angles)
RATE_STEP = math.radians(1.0 / GYRO_LSB)  # rad/s per register step
COUNT = 2 * math.pi / COUNTS_PER_TURN  # rad per encoder count


def _quantised(x, step):
    return np.round(np.asarray(x) / step) * step


def wheelie_trial(params, duration: float = 6.0, rate: float = 100.0, seed: int = 0, torque_max: float = 100.0,
                  dither: float = 3.0) -> pd.DataFrame:
    """A lift-off-and-balance log of the chair ``params`` (WheelieParams): columns t [s], phi [rad],
    dphi [rad/s], theta [rad], tau [N·m] (module docstring); ``duration`` [s], ``rate`` [Hz], the
    noise ``seed``, the motor's ``torque_max`` [N·m] and the excitation ``dither`` [N·m]."""
    from wheeliekit.control.wheelie import PAPER_K
    from wheeliekit.models import compose
    from wheeliekit.models.wheelie import phase2

    body = compose(params)
    Ts = 1.0 / rate
    x, u, p = ca.SX.sym("x", 4), ca.SX.sym("u"), ca.SX.sym("p", len(body.to_vector()))
    f = phase2()(x, u, p, ca.DM.zeros(2))
    step = ca.integrator("trial", "cvodes", {"x": x, "p": ca.vertcat(u, p), "ode": f}, 0.0, Ts,
                         {"abstol": 1e-12, "reltol": 1e-10})
    rng = np.random.default_rng(seed)
    pwm = torque_max / 255.0
    n = int(round(duration * rate))
    flips = rng.choice([-1.0, 1.0], size=n // 20 + 1)  # the dither's sign, held 0.2 s
    state = np.array([body.phi0, 0.0, 0.0, 0.0])
    pv = np.asarray(body.to_vector(), float)
    rows, last_theta = [], 0.0
    for k in range(n + 1):
        phi = _quantised(state[0] + rng.normal(0, ANGLE_NOISE), ANGLE_STEP)
        dphi = _quantised(state[1] + rng.normal(0, RATE_NOISE), RATE_STEP)
        theta = math.floor(state[2] / COUNT) * COUNT
        dtheta = (theta - last_theta) / Ts if k else 0.0
        last_theta = theta
        command = -float(PAPER_K @ np.array([phi, dphi, dtheta])) + dither * flips[k // 20]
        tau = float(np.clip(np.round(command / pwm) * pwm, -torque_max, torque_max))
        rows.append((k * Ts, phi, dphi, theta, tau))
        if k < n:
            state = np.asarray(step(x0=state, p=np.r_[tau, pv])["xf"]).ravel()
            if state[0] > body.phi0:  # the casters would touch down: the trial is a rear-wheel one
                raise RuntimeError("the synthetic trial touched down; lower the dither")
    return pd.DataFrame(rows, columns=["t", "phi", "dphi", "theta", "tau"])


def balance_trial(params=None, duration: float = 4.0, Ts: float = 0.01, seed: int = 0,
                  speed_step: float = 0.3) -> pd.DataFrame:
    """A speed-step log of the balancing chair ``params`` (BalanceParams; the prototype when None):
    columns t [s], v [m/s], omega [rad/s], dtheta3 [rad/s], theta3 [rad], V1, V2 [V]; the speed
    reference steps by ``speed_step`` [m/s] at 0.5 s and back at 2.5 s (0.1 s ramps), sampled every
    ``Ts`` [s], the noise from ``seed``; no disturbance the estimator's model would not know."""
    from wheeliekit.control.balance_designs import design_balance
    from wheeliekit.params.balance import prototype_preset
    from wheeliekit.sim.balance_scenarios import BalanceScenario, Profile, Ramp
    from wheeliekit.sim.sampled import run_sampled
    from wheeliekit.sim.sil import PythonLaw

    params = params or prototype_preset()
    law = PythonLaw(design_balance("lqr", "joystick", Ts=Ts))
    scenario = BalanceScenario("speed step", duration,
                               v_ref=Profile((Ramp(0.5, 0.6, speed_step), Ramp(2.5, 2.6, -speed_step))))
    rng = np.random.default_rng(seed)
    travel = COUNT / BELT * params.r  # m: one count of the motor-side encoder as wheel travel

    def sensed(sample):
        x = np.array(sample.x, float)
        x[0] = _quantised(x[0], travel / Ts)  # counts per period
        x[2] = _quantised(x[2] + rng.normal(0, RATE_NOISE), RATE_STEP)
        x[3] = _quantised(x[3] + rng.normal(0, ANGLE_NOISE), ANGLE_STEP)
        return x

    logged = []

    def logging_law(sample):
        seen = sensed(sample)
        voltage = law(type(sample)(sample.k, sample.t, seen, sample.wheels, sample.xdot, sample.references))
        logged.append((sample.t, *seen, *voltage))
        return voltage

    run_sampled(params, scenario, Ts, logging_law, {"controller": "lqr"})
    frame = pd.DataFrame(logged, columns=["t", "v", "omega", "dtheta3", "theta3", "V1", "V2"])
    return frame
