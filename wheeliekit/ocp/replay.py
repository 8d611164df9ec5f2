"""A lift-off optimum replayed by the exact hybrid simulator at dense output, its path constraints
checked between the optimiser's nodes as well as at them.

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


@dataclass(frozen=True)
class LiftoffReplay:
    """What the exact simulator made of a lift-off optimum: the worst value of each checked quantity
    on the dense samples, each bound's excess, and whether the optimum holds."""

    outcome: str
    """The simulator's outcome ("completed", "fall")."""
    events: list
    """The events in order ("liftoff", "touchdown", "fall")."""
    worst: dict
    """Worst value on the samples: phi_minus_phi0 [rad], torque [N·m], phi_ddot [rad/s²], traction [-],
    tracking (max |φ − φ*|) [rad], final_phi_error [rad], final_phi_rate [rad/s], feedback_rms [-]."""
    excess: dict
    """Per bound of the problem (phi, torque, phi_ddot, traction, final_phi, final_rate): worst value
    minus bound; ≤ its tolerance means met."""
    ok: bool
    """Lifted once, no touchdown or fall, every bound met within ReplayTolerances and the feedback light."""
    failed: list
    """The checks not met (names of ``excess``, "feedback", "events"); empty when ok."""
    frame: pd.DataFrame = field(repr=False)
    """The replay's samples (sim.hybrid.SERIES_COLUMNS plus phi_ddot and traction)."""

    def to_dict(self) -> dict:
        """Outcome, events, worst values, excesses and the verdict, JSON-ready."""
        return {"outcome": self.outcome, "events": self.events, "worst": self.worst, "excess": self.excess,
                "ok": self.ok, "failed": self.failed}


def replay_liftoff(result, target: WheelieParams | WheelieBody, gains: tuple[float, float] = REPLAY_GAINS,
                   sample_dt: float = 1e-3, tolerances: ReplayTolerances | None = None) -> LiftoffReplay:
    """Replay the lift-off ``result`` (ocp.liftoff.LiftoffResult, solved for ``target``) in the exact
    hybrid simulator with feedback ``gains`` (K_φ [N·m/rad], K_φ̇ [N·m·s/rad]) about the optimum,
    samples every ``sample_dt`` [s], and check its bounds (the module's docstring) within
    ``tolerances``. Returns a LiftoffReplay."""
    body = compose(target) if isinstance(target, WheelieParams) else target
    tol = tolerances or ReplayTolerances()
    options = result.options
    traj = pd.DataFrame(result.trajectory)
    t, phi, dphi, tau = (traj[c].to_numpy(float) for c in ("t", "phi", "dphi", "tau"))
    bound = options.get("torque_max") or np.inf
    k_phi, k_dphi = gains

    def law(time, x, _reference):
        u = (np.interp(time, t, tau) + k_phi * (x[0] - np.interp(time, t, phi))
             + k_dphi * (x[1] - np.interp(time, t, dphi)))
        return float(np.clip(u, -bound, bound))

    run = simulate_wheelie(body, law, Scenario("liftoff replay", result.t_final, result.t_final),
                           HybridOptions(sample_dt=sample_dt))
    frame = run.frame.copy()
    lifted = frame[frame["phase"] == 2]
    p = body.to_vector()
    states = lifted[["phi", "dphi", "theta", "dtheta"]].to_numpy(float)
    torques = lifted["tau"].to_numpy(float)
    ddphi = (np.asarray(phase2().map(len(torques))(states.T, torques[None, :], p, [0.0, 0.0]))[1]
             if len(torques) else np.array([]))
    traction = rear_traction(states, torques, p)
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
    return LiftoffReplay(run.outcome, events, worst, excess, not failed, failed, frame)
