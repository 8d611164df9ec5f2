"""An optimum replayed by the exact hybrid simulator at dense output, its path constraints checked
between the optimiser's nodes as well as at them: the lift-off (``replay_liftoff``), the curb ascent
(``replay_curb``) and the tuned gains (``replay_tuning``; the trunk's lift-off has its own simulator,
sim.trunk_replay).

The replay (``sim.hybrid.simulate_wheelie``, event-located DOP853, samples every ``sample_dt``) starts
from rest on four wheels and drives the chair with the optimum's torque, interpolated linearly between
its samples, plus light feedback on the frame angle about the optimum's,
τ = τ*(t) + K_φ·(φ − φ*(t)) + K_φ̇·(φ̇ − φ̇*(t)), clipped at the problem's torque bound: an open-loop
replay of an unstable balance would drift off whatever the optimum's accuracy. On every sample it
checks what the optimum promises: the front wheels never pushed down (φ ≤ φ0: no touchdown), |τ| ≤
torque_max, |φ̈| ≤ phi_ddot_max, |F_t|/N ≤ friction (``models.wheelie.rear_contact_forces``), and that
it ends in the balance it was asked for. A bound is met when its worst excess is within
``ReplayTolerances``; the feedback stays light (its RMS a few per cent of the torque's), so what the
replay finds is the optimum's, not the feedback's.

The curb ascent is replayed the same way (its torque step at lift-off ramped over ``LIFTOFF_RAMP`` so
that the simulator's own N_f = 0 event falls inside the ramp), from its approach speed, and checked on
every sample for what its OCP imposes at the collocation points: no touchdown, θ̇ ≥ 0 (no roll-back),
the casters' lowest point at least h + clearance wherever a caster is over the face, the torque, φ̈ and
traction bounds, and that the casters end past the face. Tuned gains need no feedforward: the closed
loop τ = −K·(φ, φ̇, θ̇) itself is simulated from rest over the tuning's horizon and checked against the
tuning's settling neighbourhood and torque bound.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from wheeliekit.models import WheelieBody, compose
from wheeliekit.models.wheelie import phase2, rear_traction, slope_balance
from wheeliekit.params.wheelie import WheelieParams
from wheeliekit.sim.hybrid import HybridOptions, simulate_wheelie
from wheeliekit.sim.scenario import Scenario

REPLAY_GAINS = (150.0, 15.0)  # N·m/rad, N·m·s/rad: light feedback on φ and φ̇ about the optimum
# the curb's: its clearance is a position 0.65 m out on the frame, so it needs φ tracked to ~0.5 mrad
# (with REPLAY_GAINS the replay's own 2.4 mrad lag would show as 1.4 mm of clearance; the feedback's
# RMS is lower with these, 0.6 % of the torque's)
CURB_REPLAY_GAINS = (400.0, 40.0)


@dataclass(frozen=True)
class ReplayTolerances:
    """How far a replayed sample may pass each bound and still meet it (SI)."""

    phi: float = 1e-6
    """φ above φ0 [rad] (the front wheels pushed down)."""
    phi_ddot: float = 0.05
    """|φ̈| above phi_ddot_max, as a fraction of the bound [-]."""
    traction: float = 0.01
    """|F_t|/N above the friction coefficient [-]."""
    final_phi: float = 0.01
    """|φ(tf) − φ*| [rad] at the end."""
    final_rate: float = 0.05
    """|φ̇(tf)| [rad/s] at the end."""
    feedback: float = 0.05
    """RMS of the feedback's torque over the optimum's [-]: more, and the replay is the feedback's."""
    clearance: float = 1e-3
    """The casters' lowest point below h + clearance over the face [m]."""
    rollback: float = 1e-3
    """Roll-back of the axle, R·θ below its running maximum [m] (θ̇ ≥ 0 imposed)."""
    end_position: float = 0.02
    """The caster axle short of the curb's end position at the optimum's end time [m]."""
    settle: float = 0.05
    """Excess over the settling neighbourhood after the settling time, as a fraction of it [-]."""


@dataclass(frozen=True)
class Replay:
    """What the exact simulator made of an optimum: the worst value of each checked quantity on the
    dense samples, each bound's excess, and whether the optimum holds."""

    outcome: str
    """The simulator's outcome ("completed", "fall")."""
    events: list
    """The events in order ("liftoff", "touchdown", "fall")."""
    worst: dict
    """Worst value on the samples, e.g. phi_minus_phi0 [rad], torque [N·m], phi_ddot [rad/s²], traction
    [-], tracking (max |φ − φ*|) [rad], final_phi_error [rad], final_phi_rate [rad/s], feedback_rms [-]
    (each replay's docstring lists its own)."""
    excess: dict
    """Per bound of the problem: worst value minus bound; ≤ its tolerance means met."""
    ok: bool
    """The expected events only, every bound met within ReplayTolerances and the feedback light."""
    failed: list
    """The checks not met (names of ``excess``, "feedback", "events"); empty when ok."""
    frame: pd.DataFrame = field(repr=False)
    """The replay's samples (sim.hybrid.SERIES_COLUMNS plus phi_ddot and traction)."""

    def to_dict(self) -> dict:
        """Outcome, events, worst values, excesses and the verdict, JSON-ready."""
        return {"outcome": self.outcome, "events": self.events, "worst": self.worst, "excess": self.excess,
                "ok": self.ok, "failed": self.failed}


def _tracked(body: WheelieBody, reference, feedforward, bound: float, gains: tuple[float, float], t_final: float,
             name: str, sample_dt: float, start_speed: float = 0.0):
    """The exact simulator's run of ``body`` under τ = τ_ff(t) + K_φ·(φ − φ*(t)) + K_φ̇·(φ̇ − φ̇*(t)),
    clipped at ``bound`` [N·m]: ``reference`` (t, φ*, φ̇*), ``feedforward`` (t, τ_ff), ``gains``
    (K_φ, K_φ̇), over ``t_final`` [s] from four wheels at ``start_speed`` [m/s], samples every
    ``sample_dt`` [s]. Returns (run, its samples, those on the rear wheels, their φ̈ [rad/s²] and
    F_t/N at the rear wheels)."""
    t, phi, dphi = reference
    ff_t, ff_tau = feedforward
    k_phi, k_dphi = gains

    def law(time, x, _reference):
        u = (np.interp(time, ff_t, ff_tau) + k_phi * (x[0] - np.interp(time, t, phi))
             + k_dphi * (x[1] - np.interp(time, t, dphi)))
        return float(np.clip(u, -bound, bound))

    run = simulate_wheelie(body, law, Scenario(name, t_final, t_final), HybridOptions(sample_dt=sample_dt),
                           start_speed=start_speed)
    frame = run.frame.copy()
    lifted = frame[frame["phase"] == 2]
    p = body.to_vector()
    states = lifted[["phi", "dphi", "theta", "dtheta"]].to_numpy(float)
    torques = lifted["tau"].to_numpy(float)
    ddphi = (np.asarray(phase2().map(len(torques))(states.T, torques[None, :], p, [0.0, 0.0]))[1]
             if len(torques) else np.array([]))
    return run, frame, lifted, ddphi, rear_traction(states, torques, p)


def replay_liftoff(result, target: WheelieParams | WheelieBody, gains: tuple[float, float] = REPLAY_GAINS,
                   sample_dt: float = 1e-3, tolerances: ReplayTolerances | None = None) -> Replay:
    """Replay the lift-off ``result`` (ocp.liftoff.LiftoffResult, solved for ``target``) in the exact
    hybrid simulator with feedback ``gains`` (K_φ [N·m/rad], K_φ̇ [N·m·s/rad]) about the optimum,
    samples every ``sample_dt`` [s], and check its bounds (the module's docstring) within
    ``tolerances``. Returns a Replay."""
    body = compose(target) if isinstance(target, WheelieParams) else target
    tol = tolerances or ReplayTolerances()
    options = result.options
    traj = pd.DataFrame(result.trajectory)
    t, phi, dphi, tau = (traj[c].to_numpy(float) for c in ("t", "phi", "dphi", "tau"))
    bound = options.get("torque_max") or np.inf
    run, frame, lifted, ddphi, traction = _tracked(body, (t, phi, dphi), (t, tau), bound, gains, result.t_final,
                                                   "liftoff replay", sample_dt)
    frame["phi_ddot"], frame["traction"] = np.nan, np.nan
    frame.loc[lifted.index, "phi_ddot"], frame.loc[lifted.index, "traction"] = ddphi, traction
    feedback = frame["tau"].to_numpy() - np.interp(frame["t"], t, tau)
    end = frame.iloc[-1]
    phi_star = slope_balance(body)[0]
    worst = {
        "phi_minus_phi0": float((lifted["phi"] - body.phi0).max()) if len(lifted) else np.nan,
        "torque": float(frame["tau"].abs().max()),
        "phi_ddot": float(np.abs(ddphi).max()) if ddphi.size else np.nan,
        "traction": float(np.abs(traction).max()) if traction.size else np.nan,
        "tracking": float(np.abs(lifted["phi"] - np.interp(lifted["t"], t, phi)).max()) if len(lifted) else np.nan,
        "final_phi_error": float(abs(end["phi"] - phi_star)), "final_phi_rate": float(abs(end["dphi"])),
        "feedback_rms": float(np.sqrt(np.mean(feedback ** 2)) / max(np.sqrt(np.mean(tau ** 2)), 1e-12)),
    }
    # the end's bounds are 0: φ(tf) = φ*, φ̇(tf) = 0
    excess = {"phi": worst["phi_minus_phi0"], "final_phi": worst["final_phi_error"],
              "final_rate": worst["final_phi_rate"]}
    met = {"phi": excess["phi"] <= tol.phi, "final_phi": excess["final_phi"] <= tol.final_phi,
           "final_rate": excess["final_rate"] <= tol.final_rate, "feedback": worst["feedback_rms"] <= tol.feedback}
    if np.isfinite(bound):
        excess["torque"] = worst["torque"] - bound
        met["torque"] = excess["torque"] <= 1e-9 * bound
    if options.get("phi_ddot_max") is not None:
        limit = options["phi_ddot_max"]
        excess["phi_ddot"] = worst["phi_ddot"] - limit
        met["phi_ddot"] = excess["phi_ddot"] <= tol.phi_ddot * limit
    if options.get("friction") is not None:
        excess["traction"] = worst["traction"] - options["friction"]
        met["traction"] = excess["traction"] <= tol.traction
    events = list(run.events["kind"])
    met["events"] = run.outcome == "completed" and events == ["liftoff"]
    failed = [name for name, holds in met.items() if not holds]
    return Replay(run.outcome, events, worst, excess, not failed, failed, frame)


LIFTOFF_RAMP = 2e-3  # s: the feedforward passes from the run-up's last torque to the wheelie's over this


def _ramped_feedforward(traj: pd.DataFrame, liftoff_time: float) -> tuple[np.ndarray, np.ndarray]:
    """(t, τ) of an optimum's torque on four wheels then on the rear wheels, its step at lift-off
    ramped over LIFTOFF_RAMP: an exact step would put the simulator's N_f = 0 event on the
    discontinuity, where it switches phases back and forth."""
    one, two = traj[traj["phase"] == 1], traj[traj["phase"] > 1]
    t_ramp = liftoff_time + LIFTOFF_RAMP
    later = two["t"].to_numpy() > t_ramp
    t = np.concatenate([one["t"], [t_ramp], two["t"].to_numpy()[later]])
    tau = np.concatenate([one["tau"], [np.interp(t_ramp, two["t"], two["tau"])], two["tau"].to_numpy()[later]])
    return t, tau


def _verdict(excess: dict, limits: dict) -> list:
    """The names of ``excess`` whose value passes its limit in ``limits`` (a missing limit: 0)."""
    return [name for name, value in excess.items() if not value <= limits.get(name, 0.0)]


def replay_curb(result, target: WheelieParams | WheelieBody, gains: tuple[float, float] = CURB_REPLAY_GAINS,
                sample_dt: float = 1e-3, tolerances: ReplayTolerances | None = None) -> Replay:
    """Replay the curb ascent ``result`` (ocp.curb.CurbResult, solved for ``target``) in the exact
    hybrid simulator from its approach speed, with the ramped feedforward and the feedback ``gains``
    (K_φ [N·m/rad], K_φ̇ [N·m·s/rad]) about the optimum, samples every ``sample_dt`` [s], and check its
    path constraints (module docstring) within ``tolerances``. ``worst``: phi_minus_phi0 [rad], torque
    [N·m], phi_ddot [rad/s²], traction [-], rollback [m], clearance_shortfall [m] (h + clearance − the
    lowest point over the face), end_shortfall [m] (the caster axle short of r_c past the face at the
    end), tracking [rad], feedback_rms [-]. Returns a Replay."""
    from wheeliekit.ocp.curb import caster_position

    body = compose(target) if isinstance(target, WheelieParams) else target
    tol = tolerances or ReplayTolerances()
    options = result.options
    traj = result.to_frame()
    t, phi, dphi = (traj[c].to_numpy(float) for c in ("t", "phi", "dphi"))
    ff_t, ff_tau = _ramped_feedforward(traj, result.liftoff_time)
    bound = result.torque_max if result.torque_max is not None else np.inf
    run, frame, lifted, ddphi, traction = _tracked(body, (t, phi, dphi), (ff_t, ff_tau), bound, gains,
                                                   result.t_final, "curb replay", sample_dt, result.approach_speed)
    r_c, face, h = result.caster_radius, result.face_x, result.curb_height
    cx, cy = caster_position(frame["phi"].to_numpy(), frame["theta"].to_numpy(), body.phi0, body.R,
                             body.wheelbase, r_c)
    over = (cx + r_c >= face) & (cx - r_c <= face)  # some part of a caster above the face
    travel = body.R * frame["theta"].to_numpy()
    feedback = frame["tau"].to_numpy() - np.interp(frame["t"], ff_t, ff_tau)
    worst = {
        "phi_minus_phi0": float((lifted["phi"] - body.phi0).max()) if len(lifted) else np.nan,
        "torque": float(frame["tau"].abs().max()),
        "phi_ddot": float(np.abs(ddphi).max()) if ddphi.size else np.nan,
        "traction": float(np.abs(traction).max()) if traction.size else np.nan,
        "rollback": float(np.max(np.maximum.accumulate(travel) - travel)),
        "clearance_shortfall": float(h + result.clearance - (cy[over] - r_c).min()) if over.any() else np.inf,
        "end_shortfall": float(face + r_c - cx[-1]),
        "tracking": float(np.abs(lifted["phi"] - np.interp(lifted["t"], t, phi)).max()) if len(lifted) else np.nan,
        "feedback_rms": float(np.sqrt(np.mean(feedback ** 2)) / max(np.sqrt(np.mean(ff_tau ** 2)), 1e-12)),
    }
    excess = {"phi": worst["phi_minus_phi0"], "clearance": worst["clearance_shortfall"],
              "end_position": worst["end_shortfall"], "feedback": worst["feedback_rms"] - tol.feedback}
    limits = {"phi": tol.phi, "clearance": tol.clearance, "end_position": tol.end_position, "feedback": 0.0}
    if not options.get("allow_reverse"):
        excess["rollback"], limits["rollback"] = worst["rollback"], tol.rollback
    if np.isfinite(bound):
        excess["torque"], limits["torque"] = worst["torque"] - bound, 1e-9 * bound
    if options.get("phi_ddot_max") is not None:
        excess["phi_ddot"] = worst["phi_ddot"] - options["phi_ddot_max"]
        limits["phi_ddot"] = tol.phi_ddot * options["phi_ddot_max"]
    if options.get("friction") is not None:
        excess["traction"], limits["traction"] = worst["traction"] - options["friction"], tol.traction
    events = list(run.events["kind"])
    failed = _verdict(excess, limits) + ([] if run.outcome == "completed" and events == ["liftoff"] else ["events"])
    frame["caster_x"], frame["caster_bottom"] = cx - face, cy - r_c
    return Replay(run.outcome, events, worst, excess, not failed, failed, frame)


def replay_tuning(result, target: WheelieParams | WheelieBody, sample_dt: float = 1e-3,
                  tolerances: ReplayTolerances | None = None) -> Replay:
    """Replay tuned gains ``result`` (ocp.gain_tuning.TuningResult for ``target``) in the exact hybrid simulator:
    the closed loop τ = −K·(φ, φ̇, θ̇) (saturated at the tuning's torque bound) from rest on four wheels
    over the tuning's horizon, samples every ``sample_dt`` [s]; checked, within ``tolerances``: one
    lift-off, no touchdown or fall, |τ| within the bound, and from the settling time on |φ|, |φ̇|, |θ̇|
    inside the tuning's neighbourhood. ``worst``: torque [N·m], phi_after_settle [rad], dphi_after_settle
    [rad/s], dtheta_after_settle [rad/s]. Returns a Replay."""
    body = compose(target) if isinstance(target, WheelieParams) else target
    tol = tolerances or ReplayTolerances()
    o = result.options
    bound = o.get("torque_max")
    law = result.controller(torque_max=bound)
    run = simulate_wheelie(body, law, Scenario("tuning replay", o["horizon"], o["horizon"]),
                           HybridOptions(sample_dt=sample_dt))
    frame = run.frame
    settled = frame[frame["t"] >= o["settle_time"]]
    worst = {"torque": float(frame["tau"].abs().max()),
             "phi_after_settle": float(settled["phi"].abs().max()),
             "dphi_after_settle": float(settled["dphi"].abs().max()),
             "dtheta_after_settle": float(settled["dtheta"].abs().max())}
    excess = {name: worst[f"{name}_after_settle"] / o[f"{name}_tol"] - 1.0 for name in ("phi", "dphi", "dtheta")}
    limits = dict.fromkeys(excess, tol.settle)
    if bound is not None:
        excess["torque"], limits["torque"] = worst["torque"] - bound, 1e-9 * bound
    events = list(run.events["kind"])
    failed = _verdict(excess, limits) + ([] if run.outcome == "completed" and events == ["liftoff"] else ["events"])
    return Replay(run.outcome, events, worst, excess, not failed, failed, frame)
