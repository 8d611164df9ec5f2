"""Nonlinear closed-loop simulation of the self-balancing chair (seed 001 ch. 6).

Any controller × mode on the derived model (eq 4.61, or eq 4.51 with the motor currents), with
voltage saturation at ±24 V and anti-windup; continuous controllers integrate their integrators
with the plant, discrete ones (Ts) sample, hold u and update ξ once per period.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from wheeliekit.models.balance import W_NAMES, plant, to_vector
from wheeliekit.params.balance import BalanceParams
from wheeliekit.sim.balance_scenarios import BalanceScenario

BALANCE_COLUMNS = {
    "t": ("s", "time"), "v": ("m/s", "forward speed"), "omega": ("rad/s", "turning rate"),
    "dtheta3": ("rad/s", "chassis pitch rate"), "theta3": ("rad", "chassis pitch, forward > 0"),
    "V1": ("V", "right motor voltage"), "V2": ("V", "left motor voltage"),
    "v_ref": ("m/s", "speed reference"), "omega_ref": ("rad/s", "turning-rate reference"),
    "theta4": ("rad", "user lean"), "alpha4": ("rad", "user lateral lean"),
    "F": ("N", "force on the chassis"), "F_I": ("N·m", "terrain moment on each wheel"),
    "beta": ("rad", "slope, uphill > 0"),
}


@dataclass(frozen=True)
class BalanceOptions:
    """Integration and verdict settings of the balance closed loop (SI): fall angle, motor inductance,
    sampling, tolerances, settled bands."""

    theta3_limit: float = 0.5
    """|θ3| beyond this is a fall [rad]."""
    inductance: bool = False
    """Motor currents as states (eq 4.51) instead of eq 4.58."""
    sample_dt: float = 0.01
    """Spacing of the output samples [s]."""
    rtol: float = 1e-7
    """Relative tolerance of the integrator (LSODA) [-]."""
    atol: float = 1e-9
    """Absolute tolerance of the integrator, in the states' units."""
    final_theta3: float = 0.02
    """Settled if |θ3(tf)| is below this [rad]."""
    final_rate: float = 0.05
    """And |θ̇3(tf)| below this [rad/s]."""
    max_evaluations: int = 400_000
    """Right-hand sides per run before it is declared stuck."""


class _Budget(Exception):
    """The integrator needed more right-hand-side evaluations than the budget allows."""


@dataclass(frozen=True)
class BalanceRun:
    """One closed-loop run: ``frame`` holds the sample grid and, after a fall, the located event
    state, so the extremes and the reason describe the same states."""

    frame: pd.DataFrame = field(repr=False)
    """The samples (columns in BALANCE_COLUMNS, SI), the fall event's state included."""
    stable: bool
    """The verdict: True when ``reason`` is ``ok``."""
    reason: str
    """``ok``, or why not: the fall (|θ3| and t), a non-finite state, a stuck integration, not settled."""
    controller: dict
    """The controller's to_dict (a sampled law's description)."""
    scenario: str
    """The scenario's name."""

    @property
    def max_abs_theta3(self) -> float:
        """Largest |θ3| [rad], the fall event's state included."""
        return float(self.frame["theta3"].abs().max())

    @property
    def max_abs_voltage(self) -> float:
        """Largest |V1| or |V2| [V] over the run."""
        return float(self.frame[["V1", "V2"]].abs().to_numpy().max())

    def final_state(self) -> dict:
        """The last row's state: v [m/s], omega [rad/s], dtheta3 [rad/s], theta3 [rad]."""
        last = self.frame.iloc[-1]
        return {k: float(last[k]) for k in ("v", "omega", "dtheta3", "theta3")}

    def to_frame(self) -> pd.DataFrame:
        """A copy of the samples (columns in BALANCE_COLUMNS), the fall event's state included."""
        return self.frame.copy()

    def to_dict(self) -> dict:
        """The verdict, the scenario's name, the largest |θ3| [rad] and |V| [V], the final state and the
        controller, for JSON."""
        return {"stable": self.stable, "reason": self.reason, "scenario": self.scenario,
                "max_abs_theta3": self.max_abs_theta3, "max_abs_voltage": self.max_abs_voltage,
                "final_state": self.final_state(), "controller": self.controller}


def scenario_inputs(sc: BalanceScenario, t: float) -> np.ndarray:
    """The model's disturbance inputs w (W_NAMES: the user's leans [rad, rad/s, rad/s²], the slope
    [rad], the terrain and chassis forces [N], the height h_C [m]) of scenario ``sc`` at time ``t`` [s]."""
    lean, lat, beta = sc.lean.eval(t), sc.lateral.eval(t), sc.slope.value(t)
    w = dict.fromkeys(W_NAMES, 0.0)
    w.update(theta4=lean[0], dtheta4=lean[1], ddtheta4=lean[2], alpha4=lat[0], dalpha4=lat[1],
             ddalpha4=lat[2], beta=beta, F_I1=sc.terrain_force(t), F_I2=sc.terrain_force(t),
             F=sc.chassis_force.value(t), h_C=sc.h_C)
    return np.array([w[n] for n in W_NAMES])


def scenario_references(controller, sc: BalanceScenario, t: float) -> np.ndarray:
    """The references of ``controller``'s mode outputs (v [m/s], ω [rad/s], θ3 = 0) in scenario ``sc`` at
    time ``t`` [s]."""
    refs = {0: sc.v_ref.value(t), 1: sc.omega_ref.value(t), 3: 0.0}
    return np.array([refs[i] for i in controller.mode.outputs])


def simulate_balance(params: BalanceParams, controller, scenario: BalanceScenario,
                     options: BalanceOptions | None = None) -> BalanceRun:
    """Closed loop from the scenario's initial state; stops early at a fall or non-finite state.

    ``params``: the chair and user (the derived model, eq 4.61, or eq 4.51 with ``options.inductance``);
    ``controller``: a designed law (LinearController, SlidingModeController, …; u the two motor voltages [V]),
    continuous, or sampled at its Ts; ``scenario``: the inputs over time and the initial state; ``options``: the
    tolerances, the fall angle and the settled bands (BalanceOptions). Returns a BalanceRun."""
    o = options or BalanceOptions()
    f, p = plant(o.inductance), to_vector(params)
    nx = 6 if o.inductance else 4
    nz = controller.n_integrators
    x0 = np.concatenate([scenario.x0, np.zeros(nx - 4), np.zeros(nz)])
    grid = np.arange(0.0, scenario.t_final + 0.5 * o.sample_dt, o.sample_dt)
    Ts = getattr(controller, "Ts", None)

    calls = [0]

    def plant_rate(t, x, u):
        calls[0] += 1
        if calls[0] > o.max_evaluations:
            raise _Budget
        return np.asarray(f(x, u, p, scenario_inputs(scenario, t))).ravel()

    def fall(t, y):
        return o.theta3_limit - abs(y[3])
    fall.terminal = True

    samples = []
    try:
        frame, reason = _integrate(controller, scenario, o, plant_rate, fall, x0, nx, grid, Ts, samples)
    except _Budget:
        frame = _frame_discrete(samples, scenario, nx) if Ts else pd.DataFrame(columns=list(BALANCE_COLUMNS))
        reason = f"integration stuck: more than {o.max_evaluations} evaluations"
        if frame.empty:
            frame = pd.DataFrame([_row(0.0, x0, (0.0, 0.0), scenario)], columns=list(BALANCE_COLUMNS))
    stable, why = _judge(frame, reason, o)
    return BalanceRun(frame, stable, why, controller.to_dict(), scenario.name)


def _integrate(controller, scenario, o, plant_rate, fall, x0, nx, grid, Ts, samples):
    if Ts:  # sample, hold, update the integrators once per period
        stops = np.arange(0.0, scenario.t_final + 1e-12, Ts)
        y, reason = x0.copy(), None
        for k, t0 in enumerate(stops[:-1]):
            t1 = stops[k + 1]
            x, z = y[:nx], y[nx:]
            r = scenario_references(controller, scenario, t0)
            u, u_raw = controller.output(x[:4], r, z)
            sol = solve_ivp(lambda t, xx: plant_rate(t, xx, u), (t0, t1), x, method="LSODA",
                            rtol=o.rtol, atol=o.atol, events=fall, dense_output=True)
            inside = grid[(grid >= t0) & (grid < sol.t[-1])]
            samples.append((inside, sol.sol(inside) if inside.size else np.zeros((nx, 0)), u, z))
            z = z + Ts * controller.integrator_rate(x[:4], r, z, u, u_raw)
            y = np.concatenate([sol.y[:, -1], z])
            if sol.status == 1 or not np.isfinite(y).all():
                samples.append((sol.t[-1:], sol.y[:, -1:], u, z))  # the event state, as continuous
                reason = "fall" if sol.status == 1 else "non-finite state"
                break
        frame = _frame_discrete(samples, scenario, nx)
    else:
        def closed(t, y):
            x, z = y[:nx], y[nx:]
            r = scenario_references(controller, scenario, t)
            u, u_raw = controller.output(x[:4], r, z)
            return np.concatenate([plant_rate(t, x, u), controller.integrator_rate(x[:4], r, z, u, u_raw)])
        stops = [0.0, *scenario.breakpoints(), scenario.t_final]
        y, reason, pieces = x0.copy(), None, []
        for t0, t1 in zip(stops[:-1], stops[1:]):
            sol = solve_ivp(closed, (t0, t1), y, method="LSODA", rtol=o.rtol, atol=o.atol,
                            events=fall, dense_output=True, max_step=0.05)
            inside = grid[(grid >= t0) & (grid < sol.t[-1])]
            if inside.size:
                pieces.append((inside, sol.sol(inside)))
            y = sol.y[:, -1]
            if sol.status == 1 or not np.isfinite(y).all():
                reason = "fall" if sol.status == 1 else "non-finite state"
                pieces.append((np.array([sol.t[-1]]), y[:, None]))
                break
            if t1 == scenario.t_final:
                pieces.append((np.array([t1]), y[:, None]))
        frame = _frame_continuous(pieces, controller, scenario, nx)
    return frame, reason


def _row(t, x, u, scenario):
    w = dict(zip(W_NAMES, scenario_inputs(scenario, t)))
    return (t, *x[:4], u[0], u[1], scenario.v_ref.value(t), scenario.omega_ref.value(t),
            w["theta4"], w["alpha4"], w["F"], w["F_I1"], w["beta"])


def _frame_continuous(pieces, controller, scenario, nx):
    rows = []
    for ts, ys in pieces:
        for k, t in enumerate(ts):
            y = ys[:, k]
            u, _ = controller.output(y[:4], scenario_references(controller, scenario, t), y[nx:])
            rows.append(_row(t, y, u, scenario))
    return pd.DataFrame(rows, columns=list(BALANCE_COLUMNS))


def _frame_discrete(samples, scenario, nx):
    rows = []
    for ts, xs, u, _ in samples:
        for k, t in enumerate(ts):
            rows.append(_row(t, xs[:, k], u, scenario))
    return pd.DataFrame(rows, columns=list(BALANCE_COLUMNS))


def _judge(frame: pd.DataFrame, reason, o: BalanceOptions) -> tuple[bool, str]:
    last = frame.iloc[-1]  # the located event state when the run fell
    if reason == "fall":
        return False, f"fall: |θ3| reached {abs(last['theta3']):.3f} rad at t = {last['t']:.2f} s"
    if reason:
        return False, reason
    if abs(last["theta3"]) > o.final_theta3 or abs(last["dtheta3"]) > o.final_rate:
        return False, (f"not settled: θ3(tf) = {last['theta3']:.4f} rad, "
                       f"θ̇3(tf) = {last['dtheta3']:.4f} rad/s")
    return True, "ok"
