"""A sampled control loop on the derived chair, for code that is not a Python law: a compiled C
controller (software in the loop) or the appendix-C firmware with its sensors.

Every period Ts the controller sees a ``Sample`` (the state, the wheel angles, the state's
derivative — what encoders and an IMU would read) and returns the two motor voltages, held until
the next sample (ZOH). Between samples the plant (eq 4.61, the one CasADi model) is integrated by
fixed-step RK4 with the scenario's inputs evaluated at every stage, compiled once per step size.
The wheel angles φ1, φ2 ride along (φ̇ = (v ± d·ω)/r, eqs 4.54–4.55).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import casadi as ca
import numpy as np
import pandas as pd

from wheeliekit.models.balance import BALANCE_PARAM_NAMES, W_NAMES, plant, to_vector
from wheeliekit.params.balance import BalanceParams
from wheeliekit.sim.balance import BALANCE_COLUMNS, BalanceOptions, BalanceRun, _judge, scenario_inputs, _row
from wheeliekit.sim.balance_scenarios import BalanceScenario


@dataclass(frozen=True)
class Sample:
    """What the sensors can see at t (SI): x = (v, ω, θ̇3, θ3), the absolute wheel angles φ1, φ2
    (right, left) and ẋ just before the sample (under the input held over the last period)."""

    k: int
    """The sample's index: t = k·Ts."""
    t: float
    """Sample time [s]."""
    x: np.ndarray
    """The state (v, ω, θ̇3, θ3) [m/s, rad/s, rad/s, rad]."""
    wheels: np.ndarray
    """The absolute wheel angles (φ1, φ2), right and left [rad]."""
    xdot: np.ndarray
    """ẋ just before the sample [m/s², rad/s², rad/s², rad/s]."""
    references: dict
    """The scenario's references at t: ``v_ref`` [m/s] and ``omega_ref`` [rad/s]."""


@dataclass(frozen=True)
class SampledOptions:
    """Settings of the zero-order-hold loop of a sampled law: RK4 substep [s], fall angle and settled bands
    (rad, rad/s)."""

    substep: float = 0.002
    """Largest RK4 step inside a period [s] (Ts is split into equal steps)."""
    theta3_limit: float = 0.5
    """|θ3| at or past this at a substep is a fall [rad]."""
    final_theta3: float = 0.02
    """Settled if |θ3(tf)| is below this [rad] (as sim.balance)."""
    final_rate: float = 0.05
    """And |θ̇3(tf)| below this [rad/s]."""


@lru_cache(maxsize=16)
def _period_function(n_sub: int, dt: float) -> ca.Function:
    """y⁺ and the largest |θ3| at the substeps after n_sub RK4 steps of ẏ = (f(x, u, p, w), φ̇)."""
    f = plant(False)
    ri, di = BALANCE_PARAM_NAMES.index("r"), BALANCE_PARAM_NAMES.index("d")
    y0, u = ca.SX.sym("y0", 6), ca.SX.sym("u", 2)
    p = ca.SX.sym("p", len(BALANCE_PARAM_NAMES))
    W = ca.SX.sym("W", len(W_NAMES), 2 * n_sub + 1)

    def rate(yy, w):
        x = yy[:4]
        return ca.vertcat(f(x, u, p, w), (x[0] + p[di] * x[1]) / p[ri], (x[0] - p[di] * x[1]) / p[ri])

    y, peak = y0, ca.SX(0)
    for i in range(n_sub):
        w0, wm, w1 = W[:, 2 * i], W[:, 2 * i + 1], W[:, 2 * i + 2]
        k1 = rate(y, w0)
        k2 = rate(y + dt / 2 * k1, wm)
        k3 = rate(y + dt / 2 * k2, wm)
        k4 = rate(y + dt * k3, w1)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        peak = ca.fmax(peak, ca.fabs(y[3]))
    return ca.Function("sampled_period", [y0, u, p, W], [y, peak])


def _constant_inputs(sc: BalanceScenario) -> bool:
    """True when no input of the scenario changes in time (the limit searches' cases)."""
    profiles = (sc.lean, sc.lateral, sc.v_ref, sc.omega_ref, sc.slope)
    return (not any(p.ramps for p in profiles) and not sc.chassis_force.pulses and not sc.terrain.pulses
            and sc.terrain_noise is None)


def run_sampled(params: BalanceParams, scenario: BalanceScenario, Ts: float,
                law: Callable[[Sample], np.ndarray], describe: dict,
                options: SampledOptions | None = None) -> BalanceRun:
    """The closed loop of ``law`` (Sample → (V1, V2) [V]) sampled every Ts [s] from the scenario's
    initial state (wheel angles 0); stops at a fall or a non-finite state. The frame holds each
    sample with the voltage applied from it. ``params``: the chair and user; ``describe``: the dict the run records
    as its controller; ``options``: substep, fall angle and settled bands (SampledOptions). Returns a BalanceRun."""
    o = options or SampledOptions()
    n_sub = max(1, int(np.ceil(Ts / o.substep - 1e-9)))  # RK4 steps of Ts/n_sub ≤ substep
    step = _period_function(n_sub, Ts / n_sub)
    f = plant(False)
    p = np.array(to_vector(params), float)
    n_steps = int(round(scenario.t_final / Ts))
    offsets = np.linspace(0.0, Ts, 2 * n_sub + 1)
    constant = _constant_inputs(scenario)
    W_const = np.tile(scenario_inputs(scenario, 0.0)[:, None], (1, offsets.size)) if constant else None
    y = np.concatenate([np.asarray(scenario.x0, float), np.zeros(2)])
    u_prev = np.zeros(2)
    rows, reason = [], None
    for k in range(n_steps):
        t = k * Ts
        w_now = W_const[:, 0] if constant else scenario_inputs(scenario, t)
        xdot = np.asarray(f(y[:4], u_prev, p, w_now)).ravel()
        refs = {"v_ref": scenario.v_ref.value(t), "omega_ref": scenario.omega_ref.value(t)}
        u = np.asarray(law(Sample(k, t, y[:4].copy(), y[4:].copy(), xdot, refs)), float)
        rows.append(_row(t, y, u, scenario))
        W = W_const if constant else np.column_stack([scenario_inputs(scenario, t + dt) for dt in offsets])
        y_next, peak = step(y, u, p, W)
        y = np.asarray(y_next).ravel()
        u_prev = u
        if not np.isfinite(y).all():
            reason = "non-finite state"
            break
        if float(peak) >= o.theta3_limit:
            reason = "fall"
            rows.append(_row(t + Ts, y, u, scenario))
            break
    else:
        rows.append(_row(n_steps * Ts, y, u_prev, scenario))
    frame = pd.DataFrame(rows, columns=list(BALANCE_COLUMNS))
    judge = BalanceOptions(theta3_limit=o.theta3_limit, final_theta3=o.final_theta3, final_rate=o.final_rate)
    stable, why = _judge(frame, reason, judge)
    return BalanceRun(frame, stable, why, describe, scenario.name)
