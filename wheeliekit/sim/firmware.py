"""The appendix-C firmware in the loop (seed 001 ch. 7 and appendix C).

The prototype's own control code (``sim/csrc/appendix_c.c``, package data: the print transcribed
line by line) is compiled with the system C compiler at run time and stepped by the simulator
every pass of its ``loop()`` (20 ms by default: the `timeChange >= 20` block, L3623), with the
sensor chain it assumes:

* **encoders**: quadrature counts of 400 per turn (100 pulses × 4 phases, §7.1 line 2817) on the
  motor-side pulley, 2.182 of its turns per wheel turn (eq 7.3, the 11:24 belt), counting the
  wheel's rotation *relative to the chassis* (the encoder's housing is on the chassis);
* **MPU-6050** (±2 g, 16384 LSB/g; ±250 °/s, 131 LSB per °/s; DLPF off, L3388–3391): the specific
  force at the sensor — gravity and the acceleration of its point, ``imu_height`` up the chassis
  from the axle — and the pitch rate, with the datasheet's noise densities (400 µg/√Hz over
  260 Hz, 0.005 °/s/√Hz over 256 Hz; InvenSense PS-MPU-6000A rev 3.4, tables 6.1–6.2), rounded to
  the 16-bit registers;
* **the bridges**: BTS7960 (Fig. 3.12) on the 24 V of the two 12 V batteries (Table 3.1): a duty
  d/255 applies ±d/255·24 V to the motor.

``FirmwareChain`` switches each element to its ideal (truth in, continuous out) to price it;
``FirmwareReading`` holds the readings the print leaves open.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from importlib import resources

import numpy as np

from wheeliekit.params.balance import BalanceParams
from wheeliekit.sim.balance import BalanceRun
from wheeliekit.sim.balance_scenarios import BalanceScenario
from wheeliekit.sim.native import load
from wheeliekit.sim.sampled import Sample, SampledOptions, run_sampled

COUNTS_PER_TURN = 400  # §7.1 (line 2817): 100 pulses × 4 quadrature phases
BELT = 2.182  # eq 7.3: encoder-shaft turns per wheel turn
FIRMWARE_RADIUS = 2.30575 * COUNTS_PER_TURN * BELT / (2 * math.pi * 1000)  # m: L3632's constant as a radius
MILLIS0 = 100  # ms before the first pass: setup's delay(100) (L3413)
ACC_LSB = 16384.0  # per g (±2 g, L3391)
GYRO_LSB = 131.0  # per °/s (±250 °/s, L3390; the firmware divides by 131.0, L3830)
ACC_NOISE = 400e-6 * math.sqrt(260.0)  # g rms: 400 µg/√Hz over the 260 Hz of the DLPF off (L3388)
GYRO_NOISE = 0.005 * math.sqrt(256.0)  # °/s rms: 0.005 °/s/√Hz over 256 Hz
V_BUS = 24.0  # V: two 12 V batteries in series (Table 3.1)
PWM_FULL = 255  # 8-bit analogWrite (§7.1)
CSOURCE = ("appendix_c.c", "appendix_c.h")


@dataclass(frozen=True)
class FirmwareChain:
    """Each element of the prototype's chain as built (True) or ideal (False)."""

    encoder_quantisation: bool = True
    """Encoder counts; ideal: the true wheel speeds (L3632, L3640)."""
    velocity_filter: bool = True
    """The 0.8682/0.1318 filter of the wheel speeds (L3636, L3644); ideal: none."""
    imu: bool = True
    """IMU noise and the 16-bit registers; ideal: exact readings."""
    kalman: bool = True
    """The angle/bias filter's pitch; ideal: the true θ3."""
    finite_difference: bool = True
    """θ̇3 from two filtered angles (L3656); ideal: the true θ̇3."""
    ki_ramp: bool = True
    """KI from 0 to 150 in 150 passes (L3664); ideal: 150 from the start."""
    pwm_quantisation: bool = True
    """8-bit truncation of the duty (L3968); ideal: the continuous command."""

    @classmethod
    def ideal(cls, **real) -> "FirmwareChain":
        """Every element ideal except those named True in ``real`` (field name → True)."""
        return cls(**{**{k: False for k in cls.__dataclass_fields__}, **real})

    def config(self, comma: bool, design=None) -> "_Config":
        """The C switches; ``comma``: read the printed constants as C parses them (FirmwareReading.constants);
        ``design``: a Freerun PI/LQR law run in place of the printed one (sampled; K over (ω, θ̇3, θ3), Ki over
        (ξω, ξθ3)); ValueError for any other law."""
        cfg = _Config(int(comma), int(not self.encoder_quantisation), int(not self.velocity_filter),
                      int(not self.kalman), int(not self.finite_difference), int(not self.ki_ramp))
        if design is not None:
            K = getattr(design, "K", None)
            if design.mode.name != "freerun" or not hasattr(K, "shape") or K.shape != (2, 3) or not design.Ts:
                raise ValueError("the firmware runs a sampled Freerun law: K over (ω, θ̇3, θ3), Ki over (ξω, ξθ3)")
            cfg.design_law, cfg.Ts = 1, float(design.Ts)
            for i in range(2):
                for j in range(3):
                    cfg.K[i][j] = float(design.K[i, j])
                for j in range(2):
                    cfg.Ki[i][j] = float(design.Ki[i, j])
        return cfg


CHAIN_ELEMENTS = tuple(FirmwareChain.__dataclass_fields__)


@dataclass(frozen=True)
class FirmwareReading:
    """Readings the print leaves open (docs/how-to/firmware.md, "The firmware in the loop")."""

    constants: str = "decimal"
    """``decimal``: -1.9, 20.347 (L3944, L3950) as eq 7.1–7.2; ``comma``: as C parses them."""
    motor_sign: float | None = None
    """Model voltage = motor_sign × bridge voltage (±1); None: −1 for the printed law (the wiring under which its
    tilt terms restore), +1 for a design law (its convention)."""
    imu_height: float = 0.35
    """Height of the MPU-6050 above the axle, on the chassis (not printed) [m]."""
    gyro_bias: float = 0.0
    """Zero-rate offset of the gyro (the sketch has no calibration) [°/s]."""
    pass_ms: int = 20
    """Time per loop() pass [ms], an integer in 1..20 (1 pass per 20 ms block). Erro(), Freerun() and Output() run
    on every pass, and both laws integrate per pass: the printed Freerun() adds KI·k·e/timeChange (timeChange: ms
    since the last 20 ms block), 3.0× / 8.3× / 72× the 20 ms passes' integral per block at 10 / 5 / 1 ms passes;
    the design law (Freerun_design, not the print) adds (KI/150)·Ts·e with Ts the design's period (20 ms), so a
    pass_ms < Ts over-integrates by Ts/pass_ms (20/pass_ms)."""
    seed: int = 0
    """Seed of the IMU noise."""

    def __post_init__(self):
        if self.constants not in ("decimal", "comma"):
            raise ValueError(f"constants = {self.constants!r}; expected decimal or comma")
        if self.motor_sign not in (None, 1.0, -1.0):
            raise ValueError(f"motor_sign = {self.motor_sign}; expected +1, -1 or None")
        if not (isinstance(self.pass_ms, int) and 1 <= self.pass_ms <= 20):
            raise ValueError(f"pass_ms = {self.pass_ms}; expected an integer in 1..20 ms")


class _Config(ctypes.Structure):
    _fields_ = [("comma_reading", ctypes.c_int), ("ideal_velocity", ctypes.c_int),
                ("no_velocity_filter", ctypes.c_int), ("ideal_pitch", ctypes.c_int),
                ("ideal_pitch_rate", ctypes.c_int), ("no_ki_ramp", ctypes.c_int),
                ("design_law", ctypes.c_int), ("K", (ctypes.c_double * 3) * 2),
                ("Ki", (ctypes.c_double * 2) * 2), ("Ts", ctypes.c_double)]


class _Kalman(ctypes.Structure):
    _fields_ = [(n, ctypes.c_float) for n in ("Q_angle", "Q_bias", "R_measure", "angle", "bias", "rate")] + \
        [("P", (ctypes.c_float * 2) * 2)]


class _State(ctypes.Structure):
    """fw_state of appendix_c.h, field by field (checked against sizeof at load)."""
    _fields_ = ([("cfg", _Config), ("KI", ctypes.c_int32)]
                + [(n, ctypes.c_int32) for n in ("prevPulses_L", "dpulse_L", "prevPulses_R", "dpulse_R")]
                + [(n, ctypes.c_double) for n in ("velocity_R", "velocity_R_filt", "velocity_L", "velocity_L_filt",
                                                  "vel_Long", "vel_Ang")]
                + [("kalmanX", _Kalman), ("kalmanY", _Kalman)]
                + [(n, ctypes.c_double) for n in ("kalAngleX", "kalAngleY", "kalAngleY_rad", "velAngle_Y",
                                                  "last_Angle_Y")]
                + [("timer", ctypes.c_uint32), ("lastTime", ctypes.c_ulong), ("timeChange", ctypes.c_ulong)]
                + [("joy_velLong", ctypes.c_double), ("joy_velAng", ctypes.c_double),
                   ("Ref_velLong_joy", ctypes.c_float), ("Ref_velAng_joy", ctypes.c_float)]
                + [(n, ctypes.c_double) for n in ("Err_vel_Long", "Err_vel_Ang", "Err_AngleY", "Ref_Ang",
                                                  "Output_P_R", "Output_I_R", "Output_P_L", "Output_I_L",
                                                  "Output_R", "Output_L")]
                + [("xi", ctypes.c_double * 2)])


class _Io(ctypes.Structure):
    _fields_ = [("pulses_R", ctypes.c_int32), ("pulses_L", ctypes.c_int32),
                ("acc", ctypes.c_double * 3), ("gyro", ctypes.c_double * 3),
                ("joy_x", ctypes.c_int), ("joy_y", ctypes.c_int),
                ("millis", ctypes.c_ulong), ("micros", ctypes.c_uint32),
                ("v_R", ctypes.c_double), ("v_L", ctypes.c_double),
                ("theta", ctypes.c_double), ("theta_rate", ctypes.c_double)]


class _Out(ctypes.Structure):
    _fields_ = [("duty_R", ctypes.c_int), ("duty_L", ctypes.c_int), ("dir_R", ctypes.c_int),
                ("dir_L", ctypes.c_int), ("command_R", ctypes.c_double), ("command_L", ctypes.c_double)]


def firmware_sources() -> dict[str, str]:
    """The transcribed firmware (package data), name → text."""
    folder = resources.files("wheeliekit").joinpath("sim/csrc")
    return {name: folder.joinpath(name).read_text(encoding="utf-8") for name in CSOURCE}


@lru_cache(maxsize=1)
def _library() -> ctypes.CDLL:
    lib = load(firmware_sources(), flags=("-std=c99", "-O2"), libs=("-lm",))
    lib.fw_state_size.restype = ctypes.c_ulong
    lib.fw_setup.argtypes = [ctypes.c_void_p, ctypes.POINTER(_Config), ctypes.POINTER(_Io)]
    lib.fw_loop.argtypes = [ctypes.c_void_p, ctypes.POINTER(_Io), ctypes.POINTER(_Out)]
    if lib.fw_state_size() != ctypes.sizeof(_State):
        raise RuntimeError("sim/firmware.py's _State does not match fw_state of appendix_c.h")
    return lib


def empty_chair(params: BalanceParams) -> BalanceParams:
    """The chair ``params`` without its user, as the prototype was tested (§7, line 2797; eq 7.1 designed
    so, line 2799): m4 = 0 and the user's inertias 0 (outside the validated user range)."""
    return params.model_copy(update={"m4": 0.0, "Ix4": 0.0, "Iy4": 0.0, "Iz4": 0.0,
                                     "Ixy4": 0.0, "Ixz4": 0.0, "Iyz4": 0.0, "name": params.name + "-empty"})


class Firmware:
    """One instance of the compiled firmware and the sensors it reads.

    ``params``: the chair and user (``empty_chair`` for the prototype as tested); ``reading``: the readings the
    print leaves open (FirmwareReading, default its defaults); ``chain``: each element as built or ideal
    (FirmwareChain, default all as built); ``design``: a sampled Freerun law run in place of the printed one (None:
    eqs 7.1–7.2 as printed). Called with a Sample once per loop() pass, it returns the two motor voltages
    (V1, V2) [V]."""

    def __init__(self, params: BalanceParams, reading: FirmwareReading | None = None,
                 chain: FirmwareChain | None = None, design=None):
        self.p, self.reading, self.chain = params, reading or FirmwareReading(), chain or FirmwareChain()
        lib = _library()
        self._lib = lib
        self.state = _State()
        self.cfg = self.chain.config(self.reading.constants == "comma", design)
        self.sign = self.reading.motor_sign if self.reading.motor_sign is not None else (
            -1.0 if design is None else 1.0)
        self.io, self.out = _Io(), _Out()
        self.rng = np.random.default_rng(self.reading.seed)
        self.started = False
        self.log: list[tuple] = []

    # --- sensors -------------------------------------------------------------------------
    def _sense(self, s: Sample) -> None:
        p, rd, ch, io = self.p, self.reading, self.chain, self.io
        v, om, dth, th = s.x
        dv, _, ddth, _ = s.xdot
        rel = s.wheels - th  # wheel angle relative to the chassis [rad]
        counts = np.floor(rel * BELT * COUNTS_PER_TURN / (2 * math.pi))
        io.pulses_R, io.pulses_L = int(counts[0]), int(counts[1])
        rates = np.array([(v + p.d * om) / p.r, (v - p.d * om) / p.r]) - dth
        io.v_R, io.v_L = FIRMWARE_RADIUS * rates
        h, g = rd.imu_height, p.g
        ax = dv + h * (ddth * math.cos(th) - dth ** 2 * math.sin(th))  # world: forward, left, up
        az = h * (-ddth * math.sin(th) - dth ** 2 * math.cos(th))
        f = (ax, v * om, az + g)  # specific force (gravity's reaction up)
        body = (f[0] * math.cos(th) - f[2] * math.sin(th), f[1], f[0] * math.sin(th) + f[2] * math.cos(th))
        acc = np.array(body) / g * ACC_LSB
        gyro = np.array([0.0, math.degrees(dth) + rd.gyro_bias, math.degrees(om)]) * GYRO_LSB
        if ch.imu:
            acc = np.clip(np.round(acc + self.rng.normal(0.0, ACC_NOISE * ACC_LSB, 3)), -32768, 32767)
            gyro = np.clip(np.round(gyro + self.rng.normal(0.0, GYRO_NOISE * GYRO_LSB, 3)), -32768, 32767)
        io.acc[:] = acc
        io.gyro[:] = gyro
        io.joy_x = int(round((s.references["v_ref"] + 0.5) * 1023))  # L3901's map, inverted
        io.joy_y = int(round((s.references["omega_ref"] + 0.3) / 0.6 * 1023))  # L3903's
        io.millis = MILLIS0 + s.k * rd.pass_ms
        io.micros = 1000 * io.millis
        io.theta, io.theta_rate = th, dth

    # --- one pass of loop() --------------------------------------------------------------
    def __call__(self, s: Sample) -> np.ndarray:
        self._sense(s)
        if not self.started:
            self._lib.fw_setup(ctypes.byref(self.state), ctypes.byref(self.cfg), ctypes.byref(self.io))
            self.started = True
        self._lib.fw_loop(ctypes.byref(self.state), ctypes.byref(self.io), ctypes.byref(self.out))
        o = self.out
        if self.chain.pwm_quantisation:
            bridge = np.array([o.dir_R * o.duty_R, o.dir_L * o.duty_L], float) / PWM_FULL * V_BUS
        else:
            bridge = np.clip([o.command_R, o.command_L], -PWM_FULL, PWM_FULL) / PWM_FULL * V_BUS
        self.log.append((s.t, o.command_R, o.command_L, o.duty_R * o.dir_R, o.duty_L * o.dir_L))
        return self.sign * bridge


HOLD_WINDOW = 2.0  # s: the end of the run the hold criterion looks at
HOLD_BAND = 0.1  # rad: largest |θ3| over that window that still counts as balanced (a limit cycle)


def judge_hold(run: BalanceRun, window: float = HOLD_WINDOW, band: float = HOLD_BAND) -> tuple[bool, str]:
    """A quantised, noisy loop keeps a small limit cycle: the BalanceRun ``run`` is balanced when it did not fall
    (nor diverge) and |θ3| ≤ band [rad] over the last ``window`` seconds. Returns (balanced, why)."""
    if run.reason.startswith(("fall", "non-finite", "integration")):
        return False, run.reason
    f = run.frame
    tail = f[f["t"] >= f["t"].iloc[-1] - window]
    worst = float(tail["theta3"].abs().max())
    if worst > band:
        return False, f"not held: |θ3| up to {worst:.3f} rad over the last {window:g} s (band {band:g} rad)"
    return True, "ok"


@dataclass(frozen=True)
class FirmwareRun:
    """A closed loop of the firmware: the run (frame, verdict) and the firmware's own outputs."""

    run: BalanceRun = field(repr=False)
    """The closed loop (frame, verdict by judge_hold)."""
    reading: FirmwareReading
    """The readings the firmware ran with."""
    chain: FirmwareChain
    """The chain it ran with."""
    pwm: np.ndarray = field(repr=False)
    """Per pass: t [s], command_R, command_L [PWM units], signed duty R, L [PWM units]."""

    @property
    def tail_max_abs_theta3(self) -> float:
        """Largest |θ3| [rad] over the last HOLD_WINDOW s: the limit cycle's amplitude if held."""
        f = self.run.frame
        return float(f.loc[f["t"] >= f["t"].iloc[-1] - HOLD_WINDOW, "theta3"].abs().max())

    def to_dict(self) -> dict:
        """The run's dict with the hold criterion, the largest |θ3| [rad] over the last HOLD_WINDOW s, the
        firmware reading and the chain."""
        return {**self.run.to_dict(), "criterion": f"no fall; |θ3| ≤ {HOLD_BAND} rad over the last {HOLD_WINDOW:g} s",
                "tail_max_abs_theta3": self.tail_max_abs_theta3,
                "reading": asdict(self.reading), "chain": asdict(self.chain)}


def simulate_firmware(params: BalanceParams, scenario: BalanceScenario, reading: FirmwareReading | None = None,
                      chain: FirmwareChain | None = None, options: SampledOptions | None = None,
                      design=None) -> FirmwareRun:
    """The appendix-C firmware balancing the chair ``params`` (use ``empty_chair`` for the
    prototype as tested) through ``scenario``; one loop() pass every ``reading.pass_ms`` [ms] (the
    integrators advance on every pass: passes shorter than 20 ms over-integrate, see
    ``FirmwareReading.pass_ms``). ``design``: a sampled Freerun law run by the firmware in place of
    its printed one; it adds (KI/150)·design.Ts·e to each integrator per pass (e in rad/s for ω,
    rad for θ3; design.Ts in s). ``reading``: the readings the print leaves open (FirmwareReading); ``chain``: each
    element as built or ideal (FirmwareChain); ``options``: the sampled loop's RK4 substep, fall angle and bands
    (SampledOptions; the verdict is judge_hold's). Returns a FirmwareRun."""
    fw = Firmware(params, reading, chain, design)
    law = ("eq 7.1-7.2 as printed in appendix C (L3944-3952)" if design is None else
           f"a {design.kind} design in place of L3944-3952")
    describe = {"kind": "firmware appendix-c", "mode": "freerun", "Ts": fw.reading.pass_ms / 1000.0,
                "law": law, **asdict(fw.reading),
                **{f"chain_{k}": v for k, v in asdict(fw.chain).items()}}
    describe["motor_sign"] = fw.sign
    run = run_sampled(params, scenario, fw.reading.pass_ms / 1000.0, fw, describe, options)
    stable, why = judge_hold(run)
    run = BalanceRun(run.frame, stable, why, run.controller, run.scenario)
    return FirmwareRun(run, fw.reading, fw.chain, np.array(fw.log))
