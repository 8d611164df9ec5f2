"""What the prototype's code does with the chair, and what each element of its chain costs.

* ``printed_verdicts``: the appendix-C firmware as printed (sim.firmware) on the empty chair, as
  tested (§7), per plant, reading of the print and wiring, its chain as built and ideal.
* ``chain_costs``: the tilt limit from rest (Table 6.1, condition 1) and the user-mass limit
  under a 10° initial tilt (Table 6.4, Freerun condition 2) of the thesis's Freerun PI designed
  for the chair (poles eq 5.13) — continuous and ideal; sampled at 20 ms with exact states; run
  by the firmware with every element of its chain ideal; with each element alone; with all but
  each; and as built. The firmware runs the design in place of its printed law
  (``design=``), so the chain is priced on a law that balances.

Verdicts and limits use ``sim.firmware.judge_hold`` (no fall; |θ3| ≤ 0.1 rad over the last 2 s of
10 s: a quantised loop keeps a limit cycle) for every row, the continuous law included (its run is
the single-run LSODA one); with the IMU's noise in the chain a value is held only if it is for each
of ``NOISE_SEEDS`` (the verdict near a limit depends on the noise).
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pandas as pd

from wheeliekit.control.balance_designs import PI_POLES, design_balance, plant_params
from wheeliekit.params.balance import BalanceParams
from wheeliekit.robustness.limits import bisect_limit
from wheeliekit.sim.balance import simulate_balance
from wheeliekit.sim.balance_scenarios import BalanceScenario
from wheeliekit.sim.firmware import (FirmwareChain, FirmwareReading, empty_chair, judge_hold,
                                     simulate_firmware)
from wheeliekit.sim.sampled import run_sampled
from wheeliekit.sim.sil import PythonLaw

T_FINAL = 10.0  # s
TILT_BRACKET, TILT_TOL = (0.0, 0.49), 0.005  # rad
WOBBLE_TILT = 0.05  # rad: the start from which the limit cycle is measured
MASS_TILT = math.radians(10.0)  # rad: Table 6.4 condition 2
MASS_HIGH, MASS_TOL = 400.0, 2.0  # kg
NOISE_SEEDS = (0, 1, 2)  # IMU noise realisations a noisy chain must hold for
ELEMENTS = tuple(f.name for f in fields(FirmwareChain))
ELEMENT_TEXT = {"encoder_quantisation": "encoder counts (400/turn, ÷2.182)",
                "velocity_filter": "velocity filter 0.8682/0.1318",
                "imu": "IMU noise and 16-bit registers", "kalman": "Kalman pitch (angle/bias filter)",
                "finite_difference": "finite-difference θ̇3", "ki_ramp": "KI ramp 0→150",
                "pwm_quantisation": "8-bit PWM (truncated)"}
COST_COLUMNS = {"plant": ("-", "simulated chair"), "variant": ("-", "law and chain"),
                "wobble": ("rad", "largest |θ3| over the last 2 s from a 0.05 rad tilt (the limit cycle)"),
                "tilt_limit": ("rad", "largest initial θ3 from rest that is held"),
                "mass_limit": ("kg", "largest user mass held from a 10° initial tilt"),
                "tilt_cost": ("rad", "tilt limit of the ideal continuous PI − this"),
                "mass_cost": ("kg", "mass limit of the ideal continuous PI − this")}


def _tilt(theta: float) -> BalanceScenario:
    return BalanceScenario("initial-tilt", T_FINAL, x0=(0.0, 0.0, 0.0, float(theta)))


def limits(run_at, base: BalanceParams) -> dict:
    """{wobble, tilt_limit, mass_limit} of ``run_at(params, scenario) → (held, run)``; NaN where
    even the bracket's low end fails; a limit at the bracket's top is reported as that top.

    ``base``: the chair; the wobble [rad] is the largest |θ3| over the last 2 s from WOBBLE_TILT (NaN
    if that run is not held), the tilt limit [rad] the largest initial θ3 in TILT_BRACKET held, the
    mass limit [kg] the largest user mass m4, from ``base``'s to MASS_HIGH, held from MASS_TILT."""
    held, run = run_at(base, _tilt(WOBBLE_TILT))
    f = run.frame
    wobble = float(f.loc[f["t"] >= f["t"].iloc[-1] - 2.0, "theta3"].abs().max())
    tilt = bisect_limit(lambda th: run_at(base, _tilt(th))[0], *TILT_BRACKET, TILT_TOL)
    mass = bisect_limit(lambda m: run_at(base.model_copy(update={"m4": m}), _tilt(MASS_TILT))[0],
                        float(base.m4), MASS_HIGH, MASS_TOL)
    return {"wobble": wobble if held else math.nan, "tilt_limit": tilt.value if tilt.stable_at_low else math.nan,
            "mass_limit": mass.value if mass.stable_at_low else math.nan}


def _continuous(law):
    def run_at(params, sc):
        run = simulate_balance(params, law, sc)
        return judge_hold(run)[0], run
    return run_at


def _sampled(law):
    def run_at(params, sc):
        run = run_sampled(params, sc, law.Ts, PythonLaw(law), law.to_dict())
        return judge_hold(run)[0], run
    return run_at


def _firmware(law, chain: FirmwareChain, reading: FirmwareReading | None = None):
    from dataclasses import replace
    reading = reading or FirmwareReading()
    seeds = NOISE_SEEDS if chain.imu else (reading.seed,)

    def run_at(params, sc):
        for seed in seeds:
            r = simulate_firmware(params, sc, replace(reading, seed=seed), chain, design=law)
            if not r.run.stable:
                return False, r.run
        return True, r.run
    return run_at


def chain_variants() -> list[tuple[str, FirmwareChain]]:
    """(label, chain): every element ideal; each alone (the IMU with the Kalman filter, as it only
    reaches the loop through it); all but each; as built."""
    out = [("firmware, every element ideal", FirmwareChain.ideal())]
    for e in ELEMENTS:
        if e == "imu":
            out.append((f"+ {ELEMENT_TEXT['kalman']} with {ELEMENT_TEXT['imu']}",
                        FirmwareChain.ideal(kalman=True, imu=True)))
        else:
            out.append((f"+ {ELEMENT_TEXT[e]} only", FirmwareChain.ideal(**{e: True})))
    for e in ELEMENTS:
        out.append((f"as built but ideal {ELEMENT_TEXT[e]}", FirmwareChain(**{e: False})))
    out.append(("firmware chain as built", FirmwareChain()))
    return out


def chain_costs(plant: str = "derived-fit", Ts: float = 0.02, variants=None) -> pd.DataFrame:
    """Tilt and mass limits of the Freerun PI designed for ``plant``: ideal continuous, sampled,
    and through the firmware's chain (``variants``: (label, FirmwareChain), default all), the sampled
    law's period ``Ts`` [s]. Returns one row per variant, the columns of COST_COLUMNS."""
    base = plant_params(plant)
    continuous = design_balance("pi", "freerun", plant)
    sampled = design_balance("pi", "freerun", plant, Ts)
    rows = [{"variant": "continuous PI, ideal (eq 5.13 poles)", **limits(_continuous(continuous), base)},
            {"variant": f"sampled PI (Ts = {Ts:g} s), exact states", **limits(_sampled(sampled), base)}]
    for label, chain in (variants if variants is not None else chain_variants()):
        rows.append({"variant": label, **limits(_firmware(sampled, chain), base)})
    frame = pd.DataFrame(rows)
    frame.insert(0, "plant", plant)
    frame["tilt_cost"] = frame["tilt_limit"].iloc[0] - frame["tilt_limit"]
    frame["mass_cost"] = frame["mass_limit"].iloc[0] - frame["mass_limit"]
    return frame


VERDICT_COLUMNS = {"plant": ("-", "simulated chair, empty (m4 = 0) as tested"),
                   "constants": ("-", "decimal: -1.9, 20.347 as meant; comma: C's comma operators as printed"),
                   "wiring": ("-", "model voltage = wiring × bridge voltage"),
                   "chain": ("-", "as built, or every element ideal"),
                   "theta3_0": ("rad", "initial chassis tilt"), "held": ("-", "judge_hold"),
                   "reason": ("-", "why not"), "max_abs_theta3": ("rad", "largest |θ3|")}


def printed_verdicts(plants=("derived", "derived-fit"), theta3_0: float = 0.02) -> pd.DataFrame:
    """The printed firmware on each empty chair from a small tilt: every reading × wiring × chain.

    ``plants``: the plant names (derived, derived-fit), each run empty (m4 = 0); ``theta3_0``: the
    initial chassis tilt [rad]. Returns one row per run, the columns of VERDICT_COLUMNS."""
    rows = []
    for plant in plants:
        chair = empty_chair(plant_params(plant))
        for constants in ("decimal", "comma"):
            for wiring in (-1.0, 1.0):
                for chain_name, chain in (("as built", FirmwareChain()), ("ideal", FirmwareChain.ideal())):
                    r = simulate_firmware(chair, _tilt(theta3_0), FirmwareReading(constants, wiring), chain)
                    rows.append({"plant": plant, "constants": constants, "wiring": wiring, "chain": chain_name,
                                 "theta3_0": theta3_0, "held": r.run.stable, "reason": r.run.reason,
                                 "max_abs_theta3": r.run.max_abs_theta3})
    return pd.DataFrame(rows)


def eq_7_design_on(params: BalanceParams, Ts: float = 0.02):
    """The printed prototype gains (eqs 7.1–7.2) as the sampled Freerun PI they were designed as,
    of period ``Ts`` [s]. ``params`` is not used: the printed gains are the same for every chair."""
    from wheeliekit import reference_seed001 as printed
    from wheeliekit.control.design import LinearController
    from wheeliekit.control.modes import mode
    K = np.asarray(printed.PROTOTYPE_PI_D_K_FREERUN_EQ_7_1["value"], float)
    Ki = np.asarray(printed.PROTOTYPE_PI_D_KI_FREERUN_EQ_7_2["value"], float)
    return LinearController("pi", mode("freerun"), K, Ki, np.array(PI_POLES["freerun"], complex), Ts,
                            meta={"source": "eqs 7.1-7.2 (printed)"})


def printed_law_radius(params: BalanceParams, wiring: float = -1.0, Ts: float = 0.02,
                       tilt_sign: float = 1.0, integral_sign: float = 1.0, integral_scale: float = 1.0) -> float:
    """Spectral radius of the printed law's sampled loop, linearised by hand from L3944–3962 (every
    element of the chain ideal, KI = 150, no clamp, the decimal reading), on the ZOH model of
    ``params`` — a check of the simulated verdict independent of the C code. State (v, ω, θ̇3, θ3,
    Output_I_R, Output_I_L); V = wiring·(24/25)·(−Output_P + Output_I) [V], Output_I +=
    KI·(k_ω·Err_ω + k_θ·Err_θ)/20 per 20 ms pass. ``tilt_sign``, ``integral_sign``,
    ``integral_scale`` alter the print: −1, −1 with wiring +1 give eq 7.1–7.2's signs (u = −K·x −
    Ki·ξ), integral_scale = 1/375 its Ts·Ki (ξ += Ts·error: the print's 150/20 per pass is 375×
    Ts = 0.02 s); all three restore the sampled design up to the firmware's 24/25 gain. On the
    empty chairs (derived / derived-fit): as printed 1.196 / 12.01 (wiring −1); Ts·Ki alone 1.038 /
    1.056; the design's signs alone 1.169 / 12.71; both 1.032 / 1.039 (the design 1.030 / 1.036)."""
    from wheeliekit.control.balance_fit import linear_model
    from wheeliekit.control.design import zoh
    from wheeliekit.sim.firmware import FIRMWARE_RADIUS, V_BUS
    Phi, Gam = zoh(*linear_model(params), Ts)
    c = FIRMWARE_RADIUS / params.r  # vel_Ang per rad/s of ω (L3632's constant)
    P = np.array([[0, 4.097 * c, -1.9, 34.33 * tilt_sign],  # −34.33·Err = +34.33·θ3
                  [0, -4.117 * c, -1.961, 34.878 * tilt_sign]])
    inc = integral_sign * integral_scale * 150 / (Ts * 1000) * np.array(
        [[0, 23.638 * c, 0, -20.347], [0, -23.704 * c, 0, -20.969]])
    G = wiring * V_BUS / 25 * np.hstack([-P + inc, np.eye(2)])
    M = np.vstack([np.hstack([Phi, np.zeros((4, 2))]) + Gam @ G, np.hstack([inc, np.eye(2)])])
    return float(np.abs(np.linalg.eigvals(M)).max())
