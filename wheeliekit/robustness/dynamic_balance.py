"""Start and stop on a slope: the self-balancing chair's dynamic-stability battery (seed 001), in the
spirit of ISO 7176-2.

The manoeuvre (``manoeuvre``): the chair stands balanced on a constant slope (the slope is brought in
over the first SLOPE_RAMP_S seconds so that the run starts from the balanced chair, not from a jolt),
is commanded to full speed at T_START, holds it, and is commanded back to zero at T_STOP; the run
ends at T_FINAL. The command is each mode's own (seed 001 §5.1): in Joystick the speed reference
v_ref steps to FULL_SPEED, the thesis's v_max = 0.5 m/s (§6.1); Indoor and Freerun do not track
v_ref — the rider's lean is the command — so the rider leans forward from T_START to T_STOP: in
Indoor the speed follows the lean and the chair stops when the rider sits up; in Freerun the speed
grows while the rider leans (§6.1: a constant lean accelerates the chair until the motors saturate)
and the chair coasts when the rider sits up, so the rider brakes by leaning back as much for as long
(T_STOP to 2·T_STOP − T_START; the thesis's Freerun trajectory leans forward, then back). The lean is
calibrated per controller on level ground (``command_lean``) so the level run reaches FULL_SPEED at
T_STOP, within MAX_LEAN. Every command rises and falls over COMMAND_RAMP_S (a smootherstep: the
joystick's and the rider's filtered step; ours).

Each run is scored as the standard scores a tip test — 3 no wheel lift, 2 a transient lift, 1 a
lift that persists or needs an anti-tipper, 0 a tip — read physically for a chair that has only two
wheels (``score``; the definitions are in BALANCE_BATTERY_COLUMNS["score"]). Uphill slopes are
positive (the model's β, eq 4.42): the chair drives up the slope and stops on it.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from wheeliekit.errors import ParameterError, UnknownNameError
from wheeliekit.models.balance import plant, to_vector, wheel_loads
from wheeliekit.params.balance import BalanceParams
from wheeliekit.sim.balance import BalanceOptions, BalanceRun, scenario_inputs, simulate_balance
from wheeliekit.sim.balance_scenarios import BalanceScenario, Profile, Ramp, plateau

CONTROLLERS = ("pi", "lqr", "smc", "robust")
MODES = ("freerun", "indoor", "joystick")
SLOPES_DEG = (0.0, 3.0, 6.0, 10.0)
MAX_SLOPE_DEG = 30.0  # |slope| accepted [deg]

FULL_SPEED = 0.5  # m/s: the thesis's v_max (§6.1), the joystick's full speed in every mode
SLOPE_RAMP_S = 2.0  # s: the slope comes in over [0, SLOPE_RAMP_S]
T_START = 4.0  # s: the command to full speed starts
T_STOP = 10.0  # s: the command back to zero starts
T_FINAL = 20.0  # s: the run's end
COMMAND_RAMP_S = 0.5  # s: every command's rise and fall (smootherstep)
PROBE_LEAN = 0.05  # rad: the lean of the level-ground calibration run
MAX_LEAN = 0.2  # rad: the largest calibrated lean, ours (a seated rider's; Tables 6.2–6.3 hold 0.2–0.4 rad)

PITCH_BAND = 0.1  # rad: score 3 keeps |θ3| within it (the thesis's §6.4 recovery test starts from 0.1 rad)
SATURATION_HOLD_S = 0.5  # s: a voltage saturated longer than this at a stretch is a persistent one
REST_SPEED = 0.1  # m/s: at rest at the end when |v(tf)| ≤ this (a fifth of full speed)
REST_RATE = 0.05  # rad/s: and |θ̇3(tf)| ≤ this (BalanceOptions.final_rate)

BALANCE_BATTERY_COLUMNS = {
    "controller": ("-", "the law: pi, lqr, smc or robust (control.balance_designs, the thesis's designs per mode)"),
    "mode": ("-", "the operating mode: freerun, indoor or joystick (seed 001 §5.1)"),
    "slope_deg": ("deg", "the ground's slope, uphill > 0: the chair drives up it and stops on it"),
    "command": ("-", "what commands full speed: v_ref (Joystick) or the rider's lean (Indoor, Freerun)"),
    "command_value": ("m/s or rad", "the command's level: v_ref [m/s], or the lean θ4 [rad] calibrated on level "
                                    "ground to reach full speed"),
    "score": ("0–3", "ISO 7176-2's scale read for two wheels (lower is worse). 3: no lift — |θ3| stays within "
                     f"{PITCH_BAND} rad, both wheels keep a positive normal force, the motors never reach their "
                     "voltage bound and the chair comes to rest. 2: a transient lift — |θ3| leaves the band, or a "
                     "motor touches its bound (at most "
                     f"{SATURATION_HOLD_S} s at a stretch), or a wheel's normal force reaches zero, and the chair "
                     "recovers (back within the band, at rest). 1: a lift that persists or needs help — the chair "
                     "stays up but |θ3| is still beyond the band at the end, or a motor stays at its bound longer "
                     f"than {SATURATION_HOLD_S} s at a stretch, or the chair is not at rest at the end "
                     f"(|v| > {REST_SPEED} m/s or |θ̇3| > {REST_RATE} rad/s: it rolls away); the prototype has no "
                     "anti-tip stops (its support system is a parking stand lowered by a lever, seed 001 §3), "
                     "so no stop angle enters. 0: a tip — |θ3| reaches the fall pitch (the simulator's fall "
                     "angle), or the run fails"),
    "peak_pitch_rad": ("rad", "largest |θ3| over the run (the fall event's state included)"),
    "fall_pitch_rad": ("rad", "the tipping pitch: |θ3| at which the simulator declares a fall"),
    "pitch_margin": ("-", "1 − peak_pitch_rad / fall_pitch_rad (0: fell)"),
    "end_pitch_rad": ("rad", "θ3 at the run's end (on a slope the balanced chair leans uphill)"),
    "min_normal_force_N": ("N", "smallest normal force on the less loaded wheel over the run, from the model's "
                                "vertical force balance (models.balance.wheel_loads)"),
    "peak_voltage_V": ("V", "largest |V1| or |V2| over the run, against the 24 V supply"),
    "saturated_s": ("s", "longest stretch with a motor at its voltage bound"),
    "speed_before_stop_m_s": ("m/s", "v just before the command back to zero (full speed is 0.5 m/s)"),
    "end_speed_m_s": ("m/s", "v at the run's end"),
    "reason": ("-", "the score in words: the margin, what lifted or persisted, or when it fell"),
}


def manoeuvre(mode: str, slope_deg: float, command: float | None = None) -> BalanceScenario:
    """The start-and-stop scenario of ``mode`` on a constant slope ``slope_deg`` [deg, uphill > 0].

    ``command``: Joystick's v_ref level [m/s] (None: FULL_SPEED), or Indoor's and Freerun's lean θ4 [rad]
    (None: PROBE_LEAN). The slope comes in over [0, SLOPE_RAMP_S] s; the command rises at T_START and falls at
    T_STOP over COMMAND_RAMP_S s each (Freerun: then the same lean backward until 2·T_STOP − T_START); the run
    lasts T_FINAL s. UnknownNameError for an unknown mode."""
    if mode not in MODES:
        raise UnknownNameError("mode", mode, list(MODES))
    slope = Profile((Ramp(0.0, SLOPE_RAMP_S, math.radians(slope_deg)),))
    name = f"start-stop-{mode}-{slope_deg:g}deg"
    up, down = (T_START, T_START + COMMAND_RAMP_S), (T_STOP, T_STOP + COMMAND_RAMP_S)
    if mode == "joystick":
        level = FULL_SPEED if command is None else command
        return BalanceScenario(name, T_FINAL, v_ref=Profile(plateau(*up, *down, level)), slope=slope)
    lean = PROBE_LEAN if command is None else command
    if mode == "indoor":
        return BalanceScenario(name, T_FINAL, lean=Profile(plateau(*up, *down, lean)), slope=slope)
    brake = 2 * T_STOP - T_START
    back = plateau(T_STOP, down[1], brake, brake + COMMAND_RAMP_S, -lean)
    return BalanceScenario(name, T_FINAL, lean=Profile((*plateau(*up, *down, lean), *back)), slope=slope)


def _speed_before_stop(run: BalanceRun) -> float:
    f = run.frame
    before = f[f["t"] <= T_STOP]
    return float(before["v"].iloc[-1]) if len(before) and run.frame["t"].iloc[-1] >= T_STOP else float("nan")


def command_lean(params: BalanceParams, controller, mode: str, options: BalanceOptions | None = None) -> float:
    """The rider's lean θ4 [rad] that takes the chair to FULL_SPEED on level ground in Indoor or Freerun.

    One level-ground run of ``manoeuvre`` with PROBE_LEAN; the speed just before T_STOP scales it linearly
    (PROBE_LEAN · FULL_SPEED / v), at most MAX_LEAN. ``params``: the chair and user; ``controller``: the designed
    law of ``mode``; ``options``: the simulator's. If the probe falls or does not move forward, MAX_LEAN."""
    run = simulate_balance(params, controller, manoeuvre(mode, 0.0, PROBE_LEAN), options)
    v = _speed_before_stop(run)
    if not np.isfinite(v) or v <= 0.0:
        return MAX_LEAN
    return min(MAX_LEAN, PROBE_LEAN * FULL_SPEED / v)


@dataclass(frozen=True)
class RunMeasures:
    """What a run's score is read from (SI)."""

    fell: bool
    """|θ3| reached the fall pitch (or the run failed: see ``failure``)."""
    fall_pitch: float
    """The fall (tipping) pitch [rad]."""
    peak_pitch: float
    """Largest |θ3| [rad]."""
    end_pitch: float
    """θ3 at the end [rad]."""
    end_speed: float
    """v at the end [m/s]."""
    end_rate: float
    """θ̇3 at the end [rad/s]."""
    min_normal: float
    """Smallest normal force on the less loaded wheel [N] (NaN: not known)."""
    peak_voltage: float
    """Largest |V| [V]."""
    u_max: float
    """The voltage bound [V]."""
    saturated: float
    """Longest stretch at the voltage bound [s]."""
    end_time: float = T_FINAL
    """When the run ended [s] (at a fall, the fall's time)."""
    failure: str = ""
    """Why the run failed other than by falling ("": it did not)."""


def score(m: RunMeasures) -> tuple[int, str]:
    """The 0–3 score of a run and its reason in words (BALANCE_BATTERY_COLUMNS["score"] defines the values).

    ``m``: the run's measures. 0: fell or failed; 1: up but beyond PITCH_BAND at the end, at the voltage bound
    longer than SATURATION_HOLD_S at a stretch, or not at rest (REST_SPEED, REST_RATE); 2: the band left, the
    bound touched or a wheel unloaded, and recovered; 3: none of these."""
    of = f"peak pitch {m.peak_pitch:.3f} of {m.fall_pitch:.3g} rad"
    if m.failure:
        return 0, f"run failed at {m.end_time:.2f} s: {m.failure}"
    if m.fell:
        when = ", before the start command (standing on the slope)" if m.end_time < T_START else ""
        return 0, f"fell at {m.end_time:.2f} s{when}: |θ3| reached the fall pitch {m.fall_pitch:.3g} rad"
    persists = []
    if abs(m.end_pitch) > PITCH_BAND:
        persists.append(f"|θ3| still {abs(m.end_pitch):.3f} rad at the end, beyond the {PITCH_BAND} rad band")
    if m.saturated > SATURATION_HOLD_S:
        persists.append(f"a motor at its {m.u_max:.3g} V bound for {m.saturated:.2f} s at a stretch")
    if abs(m.end_speed) > REST_SPEED or abs(m.end_rate) > REST_RATE:
        persists.append(f"not at rest at the end (v = {m.end_speed:.2f} m/s, θ̇3 = {m.end_rate:.3f} rad/s)")
    if persists:
        return 1, f"held up, {of}, but " + "; ".join(persists)
    transient = []
    if m.peak_pitch > PITCH_BAND:
        transient.append(f"left the {PITCH_BAND} rad band")
    if m.saturated > 0.0:
        transient.append(f"touched the {m.u_max:.3g} V bound ({m.saturated:.2f} s)")
    if m.min_normal <= 0.0:
        transient.append("a wheel's normal force reached zero")
    normal = "" if not np.isfinite(m.min_normal) else f", N ≥ {m.min_normal:.0f} N"
    if transient:
        return 2, f"recovered: {of}{normal}; transiently " + ", ".join(transient)
    return 3, f"held: {of}{normal}, peak {m.peak_voltage:.1f} V"


def _longest_saturation(frame: pd.DataFrame, u_max: float) -> float:
    """Longest stretch of samples with a motor at the bound [s], each sample counting one sample spacing."""
    t = frame["t"].to_numpy()
    at = frame[["V1", "V2"]].abs().to_numpy().max(axis=1) >= u_max * (1 - 1e-9)
    if len(t) < 2 or not at.any():
        return 0.0
    dt = float(np.median(np.diff(t)))
    longest, start = 0.0, None
    for k, flag in enumerate([*at, False]):
        if flag and start is None:
            start = k
        elif not flag and start is not None:
            longest = max(longest, float(t[k - 1] - t[start]) + dt)
            start = None
    return longest


def min_normal_force(params: BalanceParams, run: BalanceRun, scenario: BalanceScenario) -> float:
    """Smallest normal force on the less loaded wheel over ``run`` [N] (models.balance.wheel_loads at every
    sample, θ̈3 from the plant at the sample's state and voltages). ``params``: the chair of the run;
    ``scenario``: the run's inputs."""
    f = run.frame
    p = to_vector(params)
    X = f[["v", "omega", "dtheta3", "theta3"]].to_numpy().T
    U = f[["V1", "V2"]].to_numpy().T
    W = np.column_stack([scenario_inputs(scenario, t) for t in f["t"]])
    n = X.shape[1]
    xdot = np.asarray(plant(False).map(n)(X, U, np.tile(np.asarray(p)[:, None], n), W))
    _, n_min = wheel_loads().map(n)(X, xdot[2:3, :], np.tile(np.asarray(p)[:, None], n), W)
    return float(np.min(np.asarray(n_min)))


def measure(params: BalanceParams, controller, run: BalanceRun, scenario: BalanceScenario,
            options: BalanceOptions | None = None) -> RunMeasures:
    """The RunMeasures of ``run`` (of ``controller`` on ``params`` in ``scenario``, simulated with ``options``)."""
    o = options or BalanceOptions()
    f = run.frame
    last = f.iloc[-1]
    fell = run.reason.startswith("fall")
    failure = "" if fell or run.reason == "ok" or run.reason.startswith("not settled") else run.reason
    u_max = float(getattr(controller, "u_max", 24.0))
    normal = min_normal_force(params, run, scenario) if len(f) else float("nan")
    return RunMeasures(fell=fell, fall_pitch=o.theta3_limit, peak_pitch=run.max_abs_theta3,
                       end_pitch=float(last["theta3"]), end_speed=float(last["v"]), end_rate=float(last["dtheta3"]),
                       min_normal=normal, peak_voltage=run.max_abs_voltage, u_max=u_max,
                       saturated=_longest_saturation(f, u_max), end_time=float(last["t"]), failure=failure)


def battery_row(params: BalanceParams, controller, mode: str, slope_deg: float, command: float | None = None,
                options: BalanceOptions | None = None, name: str | None = None) -> tuple[dict, BalanceRun]:
    """One scored run of the manoeuvre: (the row in BALANCE_BATTERY_COLUMNS, the BalanceRun).

    ``params``: the chair and user; ``controller``: a designed law of ``mode``; ``slope_deg`` [deg, uphill > 0];
    ``command``: the command's level (``manoeuvre``; None: Joystick's FULL_SPEED, the others' ``command_lean``);
    ``options``: the simulator's; ``name``: the controller's label in the row (None: its kind)."""
    if not np.isfinite(slope_deg) or abs(slope_deg) > MAX_SLOPE_DEG:
        raise ParameterError("slope", slope_deg, f"a slope in [-{MAX_SLOPE_DEG:g}, {MAX_SLOPE_DEG:g}] deg")
    if command is None and mode != "joystick":
        command = command_lean(params, controller, mode, options)
    sc = manoeuvre(mode, slope_deg, command)
    run = simulate_balance(params, controller, sc, options)
    m = measure(params, controller, run, sc, options)
    s, reason = score(m)
    level = FULL_SPEED if command is None else command
    row = {"controller": name or getattr(controller, "kind", type(controller).__name__), "mode": mode,
           "slope_deg": float(slope_deg), "command": "v_ref" if mode == "joystick" else "lean",
           "command_value": float(level), "score": s, "peak_pitch_rad": m.peak_pitch,
           "fall_pitch_rad": m.fall_pitch, "pitch_margin": max(0.0, 1.0 - m.peak_pitch / m.fall_pitch),
           "end_pitch_rad": m.end_pitch, "min_normal_force_N": m.min_normal, "peak_voltage_V": m.peak_voltage,
           "saturated_s": m.saturated, "speed_before_stop_m_s": _speed_before_stop(run),
           "end_speed_m_s": m.end_speed, "reason": reason}
    return row, run


@dataclass(frozen=True)
class Battery:
    """A battery's table (one row per controller × mode × slope, columns in BALANCE_BATTERY_COLUMNS) and its
    runs by (controller, mode, slope_deg)."""

    table: pd.DataFrame
    """The scored rows."""
    runs: dict = field(repr=False, default_factory=dict)
    """(controller, mode, slope_deg [deg]) → BalanceRun."""

    def worst(self) -> tuple[str, str, float]:
        """(controller, mode, slope_deg) of the worst run: the lowest score, then the smallest pitch margin."""
        t = self.table.sort_values(["score", "pitch_margin"], kind="stable").iloc[0]
        return str(t["controller"]), str(t["mode"]), float(t["slope_deg"])


def run_battery(controllers=CONTROLLERS, modes=MODES, slopes_deg=SLOPES_DEG, params: BalanceParams | None = None,
                plant_name: str = "derived", options: BalanceOptions | None = None) -> Battery:
    """Every controller × mode × slope of the manoeuvre, scored: a Battery.

    ``controllers``: names from CONTROLLERS (designed by control.balance_designs.design_balance per mode on
    ``plant_name``); ``modes``: from MODES; ``slopes_deg``: slopes [deg, uphill > 0, |slope| ≤ MAX_SLOPE_DEG];
    ``params``: the simulated chair and user (None: the plant's own set, plant_params; the laws are designed on the
    nominal plant either way); ``options``: the
    simulator's (the fall pitch among them). UnknownNameError for an unknown controller or mode."""
    from wheeliekit.control.balance_designs import design_balance, plant_params

    for c in controllers:
        if c not in CONTROLLERS:
            raise UnknownNameError("controller", c, list(CONTROLLERS))
    for m in modes:
        if m not in MODES:
            raise UnknownNameError("mode", m, list(MODES))
    for s in slopes_deg:
        if not np.isfinite(s) or abs(s) > MAX_SLOPE_DEG:
            raise ParameterError("slope", s, f"a slope in [-{MAX_SLOPE_DEG:g}, {MAX_SLOPE_DEG:g}] deg")
    params = params or plant_params(plant_name)
    rows, runs = [], {}
    for c, m in itertools.product(controllers, modes):
        law = design_balance(c, m, plant_name)  # the nominal design, as the thesis designs it
        lean = None if m == "joystick" else command_lean(params, law, m, options)
        for s in slopes_deg:
            row, run = battery_row(params, law, m, float(s), lean, options, name=c)
            rows.append(row)
            runs[(c, m, float(s))] = run
    return Battery(pd.DataFrame(rows, columns=list(BALANCE_BATTERY_COLUMNS)), runs)


def balance_battery(controllers=CONTROLLERS, modes=MODES, slopes_deg=SLOPES_DEG,
                    params: BalanceParams | None = None) -> pd.DataFrame:
    """The battery's table: one row per controller × mode × slope (columns in BALANCE_BATTERY_COLUMNS: the
    0–3 score, peak pitch [rad] against the fall pitch [rad], their margin, the smallest wheel normal force [N],
    the peak voltage [V] and the reason in words).

    ``controllers``: from CONTROLLERS; ``modes``: from MODES; ``slopes_deg``: slopes [deg, uphill > 0];
    ``params``: the chair and user (None: the derived plant's prototype). See run_battery."""
    return run_battery(controllers, modes, slopes_deg, params).table


def score_table(table: pd.DataFrame) -> pd.DataFrame:
    """The scores as controller × mode rows and one column per slope (named like ``3°``), plus ``worst``, the
    row's lowest score. ``table``: a battery's table (BALANCE_BATTERY_COLUMNS)."""
    wide = table.pivot_table(index=["controller", "mode"], columns="slope_deg", values="score", sort=False)
    wide.columns = [f"{s:g}°" for s in wide.columns]
    wide = wide.astype(int).reset_index()
    wide["worst"] = wide[[c for c in wide.columns if c.endswith("°")]].min(axis=1)
    return wide
