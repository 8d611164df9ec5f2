"""The φ-sensor calibration claim of seed 000 §3.2, measured.

The paper says its law τ = −K·(φ, φ̇, θ̇) "provides tolerance to calibration errors of the φ angle
sensor" because φ̇, not only φ, is a state. Here the law sees φ_m = φ + δ (a constant calibration
offset δ [rad]) and gains scaled by a factor c (gain error), τ = −c·K·(φ + δ, φ̇, θ̇), from rest with
four wheels down through lift-off and the hold (``rise_scenario(t_final)``), on the batch simulator.

The offset is simulated exactly as a constant reference on the φ output: StateFeedback with
``reference_output = 0`` computes −K·(y − r·e_φ), so r = −δ gives −K·(φ + δ, φ̇, θ̇). (The test
checks this against ``sim.hybrid.simulate_wheelie`` with a plain Python law that adds δ to φ.)

What an offset does at steady state (phase 2, no wind; ``steady_state``). Without rolling
resistance (f_w = 0, the presets' value, paper §2.2) the upper body can only hold still upright
(true φ = 0; a constant lean needs a constant acceleration, which a proportional θ̇ term cannot
sustain), so τ = 0 there and −K_φ·δ − K_θ̇·θ̇ = 0: the chair rolls at the constant wheel speed
θ̇_ss = −K_φ·δ / K_θ̇ [rad/s] (v = R·θ̇_ss [m/s]) while the sensor reads δ. The drift has a sign: with
K_φ and K_θ̇ of the same sign (the paper's, the tuned and the robust K: all gains negative) δ > 0 —
the sensor reads the lean too far forward — rolls the chair backward (θ̇_ss < 0; θ > 0 is forward),
δ < 0 forward. With rolling resistance f_w > 0 the steady state is no longer τ = 0: the wheels must
push against the resistance, τ_ss = f_w·(Mc + Mr)·g·R·sgn(θ̇) [N·m], and the upper body balances
that torque's reaction by leaning into the roll, sin φ_ss = τ_ss / (Mc·g·l), so
θ̇_ss = −(K_φ·(φ_ss + δ) + τ_ss) / K_θ̇ (for |θ̇_ss| well above the model's 0.01 rad/s sign
smoothing). With the paper's K, the nominal user and f_w = 0.01, δ = +0.01 rad gives
φ_ss = −0.0086 rad and θ̇_ss = −0.430 rad/s (−0.455 rad/s with f_w = 0); the lean is the same for
every δ of one sign and uses 86 % of the default settled band ``phi_band`` = 0.01 rad. The study
reports the simulated final lean φ(tf) and θ̇(tf) beside the f_w = 0 prediction.

A run fails by a fall (φ < −fall angle), a touchdown, no lift-off, a lean not settled at tf
(|φ(tf)| > ``phi_band``), or a runaway wheel speed (|R·θ̇(tf)| > ``speed_max``, default 1.0 m/s).
The tolerated offset of a law is the largest |δ| of the grid up to which every offset of both signs
(and, with gain errors, every gain scale) succeeds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from wheeliekit.control.state_feedback import StateFeedback
from wheeliekit.models import WheelieBody
from wheeliekit.sim.scenario import Scenario, Step
from wheeliekit.sim.wheelie_batch import WheelieBatchOptions, simulate_wheelie_batch

OFFSETS = tuple(s * v for v in (0.01, 0.02, 0.03, 0.05, 0.07, 0.10) for s in (-1.0, 1.0))  # rad
GAIN_SCALES = (0.8, 1.0, 1.2)  # −
COLUMNS = {
    "law": ("-", "which K (paper, tuned, robust, ...)"),
    "offset": ("rad", "φ-sensor calibration offset δ (the law sees φ + δ)"),
    "gain_scale": ("-", "gain error: the law uses gain_scale·K"),
    "ok": ("-", "lifted, no fall, no touchdown, settled lean, wheel speed within speed_max"),
    "reason": ("-", "why not, or 'ok'"),
    "final_phi": ("rad", "true lean φ(tf)"),
    "final_dtheta": ("rad/s", "wheel speed θ̇(tf)"),
    "final_speed": ("m/s", "R·θ̇(tf)"),
    "predicted_dtheta": ("rad/s", "steady state −K_φ·δ / K_θ̇ without rolling resistance (module docstring)"),
    "peak_torque": ("N·m", "largest |τ| over the run"),
    "liftoff_s": ("s", "lift-off time (NaN: none)"),
}


def steady_state(body: WheelieBody, K, offset: float) -> dict:
    """The hold's steady state under a φ-sensor offset δ = ``offset`` [rad] and τ = −K·(φ + δ, φ̇, θ̇)
    (module docstring): {"phi" [rad], "dtheta" [rad/s], "speed" [m/s], "torque" [N·m]}, with the
    body's rolling resistance f_w (0: φ = 0, τ = 0, θ̇ = −K_φ·δ / K_θ̇). The direction of the roll
    is that of the f_w = 0 drift."""
    K = np.asarray(K, float)
    direction = float(np.sign(-K[0] * offset / K[2]))
    torque = body.f_w * (body.Mc + body.Mr) * body.g * body.R * direction
    phi = float(np.arcsin(torque / (body.Mc * body.g * body.l)))
    dtheta = float(-(K[0] * (phi + offset) + torque) / K[2])
    return {"phi": phi, "dtheta": dtheta, "speed": body.R * dtheta, "torque": torque}


def offset_law(K, torque_max: float | None = None, name: str = "law") -> StateFeedback:
    """τ = −K·(φ − r, φ̇, θ̇): with r = −δ, the law of a φ sensor reading φ + δ; K [N·m per unit of y],
    |τ| ≤ ``torque_max`` [N·m] (None: unbounded), ``name`` the law's label. Returns a StateFeedback."""
    return StateFeedback(np.asarray(K, float), (0, 1, 3), 0, torque_max, name)


def offset_scenario(offset: float, t_final: float = 20.0) -> Scenario:
    """Rise and hold from rest with the φ-sensor offset δ = ``offset`` [rad] as the φ reference r = −δ
    from t = 0, to ``t_final`` [s] (the rise the first min(5, t_final) s)."""
    return Scenario(f"sensor offset {offset:+.3f} rad", t_final=t_final, t_rise=min(5.0, t_final),
                    reference=(Step(0.0, -float(offset)),), meta={"phi_sensor_offset": float(offset)})


@dataclass(frozen=True)
class SensorErrorStudy:
    """Runs of each law over the offsets × gain scales, and the offset each law tolerates."""

    frame: pd.DataFrame
    """One row per run (COLUMNS)."""
    tolerated: dict
    """Law → largest tolerated |δ| [rad] (0.0: not even the smallest)."""
    first_failure: dict
    """Law → the failing run at the next |δ| (a dict of its row), or None."""
    gains: dict
    """Law → K."""
    speed_max: float
    """Largest |R·θ̇(tf)| a run may end with [m/s]."""
    t_final: float
    """Duration of each run [s]."""

    def to_frame(self) -> pd.DataFrame:
        """A copy of the runs, one row per law × offset × gain scale (columns in COLUMNS)."""
        return self.frame.copy()

    def to_dict(self) -> dict:
        """The tolerated offset [rad] and first failure per law, the gains, speed_max [m/s], t_final [s],
        every run as a plain dict and each column's meaning [unit]."""
        return {"tolerated_offset": self.tolerated, "first_failure": self.first_failure,
                "gains": {k: [float(v) for v in K] for k, K in self.gains.items()},
                "speed_max": self.speed_max, "t_final": self.t_final,
                "runs": self.frame.to_dict(orient="records"),
                "columns": {k: f"{d} [{u}]" for k, (u, d) in COLUMNS.items()}}


def _reason(fell, t_end, lifted, touchdown_s, phi, speed, phi_band, speed_max) -> str:
    if fell:
        return f"fall at t = {t_end:.2f} s"
    if not lifted:
        return "no lift-off"
    if np.isfinite(touchdown_s):
        return f"touchdown at t = {touchdown_s:.2f} s"
    if not np.isfinite(phi) or abs(phi) > phi_band:
        return f"lean not settled: |φ(tf)| = {abs(phi):.4f} rad"
    if abs(speed) > speed_max:
        return f"runaway wheel speed: |v(tf)| = {abs(speed):.2f} m/s"
    return "ok"


def offset_runs(cases, torque_max: float | None = None, speed_max: float = 1.0, phi_band: float = 0.01,
                t_final: float = 20.0, options: WheelieBatchOptions | None = None) -> list[dict]:
    """One row (COLUMNS) per case of ``cases`` (body, law name, K, offset δ [rad], gain scale c), all in
    one batch run: the law τ = −c·K·(φ + δ, φ̇, θ̇) from rest through lift-off and the hold.

    ``torque_max``: the laws' bound [N·m] (None: unbounded); a run fails by a fall, no lift-off, a
    touchdown, |φ(tf)| > ``phi_band`` [rad] or |R·θ̇(tf)| > ``speed_max`` [m/s]; ``t_final`` [s]: each
    run's length; ``options``: the batch simulator's."""
    scenarios = {d: offset_scenario(d, t_final) for d in {float(c[3]) for c in cases}}
    Ks = [float(c) * np.asarray(K, float) for _, _, K, _, c in cases]
    laws = [offset_law(K, torque_max, name) for K, (_, name, _, _, _) in zip(Ks, cases)]
    run = simulate_wheelie_batch([c[0] for c in cases], laws, [scenarios[float(c[3])] for c in cases], options)
    rows = []
    for i, ((body, name, _, d, c), K) in enumerate(zip(cases, Ks)):
        d, c = float(d), float(c)
        phi, dth = float(run.final[0, i]), float(run.final[3, i])
        speed = body.R * dth
        reason = _reason(bool(run.fell[i]), float(run.t_end[i]), bool(np.isfinite(run.liftoff_s[i])),
                         float(run.touchdown_s[i]), phi, speed, phi_band, speed_max)
        rows.append({"law": name, "offset": d, "gain_scale": c, "ok": reason == "ok", "reason": reason,
                     "final_phi": phi, "final_dtheta": dth, "final_speed": speed,
                     "predicted_dtheta": -K[0] * d / K[2], "peak_torque": float(run.peak_torque[i]),
                     "liftoff_s": float(run.liftoff_s[i])})
    return rows


def sensor_error_study(body: WheelieBody, gains: dict, offsets=OFFSETS, gain_scales=GAIN_SCALES,
                       torque_max: float | None = None, speed_max: float = 1.0, phi_band: float = 0.01,
                       t_final: float = 20.0, options: WheelieBatchOptions | None = None) -> SensorErrorStudy:
    """Every law of ``gains`` (name → K) × offset [rad] × gain scale, in one batch run, for ``body``:
    ``offsets`` δ [rad], ``gain_scales`` c [-]; ``torque_max`` [N·m], ``speed_max`` [m/s],
    ``phi_band`` [rad], ``t_final`` [s] and ``options`` as in ``offset_runs``. Returns a
    SensorErrorStudy."""
    cases = [(body, name, gains[name], float(d), float(c)) for name in gains for d in offsets for c in gain_scales]
    frame = pd.DataFrame(offset_runs(cases, torque_max, speed_max, phi_band, t_final, options))
    tolerated, first = tolerated_offsets(frame)
    return SensorErrorStudy(frame, tolerated, first, dict(gains), speed_max, t_final)


def tolerated_offsets(frame: pd.DataFrame) -> tuple[dict, dict]:
    """Per law of a frame of runs (law, offset, ok, ...): the largest |δ| up to which every run of
    both signs and every gain scale is ok (0.0: not even the smallest), and the first failing run."""
    tolerated, first = {}, {}
    for name in dict.fromkeys(frame["law"]):
        sub = frame[frame["law"] == name]
        ok_by = sub.groupby(sub["offset"].abs())["ok"].all().sort_index()
        bad = ok_by[~ok_by]
        limit = ok_by.index[ok_by.index < bad.index[0]].max() if len(bad) else ok_by.index.max()
        tolerated[name] = float(limit) if np.isfinite(limit) else 0.0
        if len(bad):
            fail = sub[(sub["offset"].abs() == bad.index[0]) & ~sub["ok"]].iloc[0]
            first[name] = {k: (v.item() if hasattr(v, "item") else v) for k, v in fail.items()}
        else:
            first[name] = None
    return tolerated, first
