"""One K for many users: the box of users a robust K is tuned over, and the K itself (the numbers
come from ``ocp.robust_tuning``; nothing is recomputed another way here).

Controller ``"robust"`` of a wheelie study is the K of ``robust_tune(robust_box, robust_scenarios,
robust_objective)`` about the preset (like ``"tuned"``, designed on the preset, not on the study's
``base``). The tuning is deterministic: ``robust_design`` keeps it in the process's design cache
under kind ``"robust-K"``, keyed by box, S, objective and base, so the local pool's warm-up tunes it
once before the fork and the workers inherit it.
"""

from __future__ import annotations

import json

import numpy as np

from wheeliekit.sweeps.designs import cached

DEFAULT_BOX = {"user.mass": (60.0, 90.0), "user.stature": (1.60, 1.90), "user.offset": (-0.05, 0.10)}
ROBUST_KIND = "robust-K"  # the design cache's kind of robust tunings


def robust_box(spec) -> dict:
    """The robust_box of ``spec`` (DEFAULT_BOX when it gives none): dotted parameter name →
    (low, high), in the parameter's unit."""
    return {k: (float(lo), float(hi)) for k, (lo, hi) in (spec.robust_box or DEFAULT_BOX).items()}


def scaled_box(box: dict, scale: float) -> dict:
    """``box`` (name → (low, high)) with each half-width × ``scale`` [-] about its centre."""
    out = {}
    for k, (lo, hi) in box.items():
        c, h = 0.5 * (lo + hi), 0.5 * (hi - lo) * scale
        out[k] = (round(c - h, 12), round(c + h, 12))
    return out


def _base_key(base) -> str:
    return base.model_dump_json() if hasattr(base, "model_dump_json") else repr(base)


def robust_design(spec, base):
    """The RobustTuningResult behind controller "robust" for ``spec`` about parameters ``base``
    (no per-user solves: only its K is used), tuned once per process."""
    from wheeliekit.ocp.robust_tuning import robust_tune

    box, S, objective = robust_box(spec), spec.robust_scenarios, spec.robust_objective or "mean"
    key = json.dumps([sorted(box.items()), S, objective, _base_key(base)])
    return cached((ROBUST_KIND, key), lambda: robust_tune(box, S, objective, base=base, own=False))


def robust_controller(spec, base):
    """τ = −K·(φ, φ̇, θ̇) with the robust K of ``spec`` tuned about parameters ``base``
    (``robust_design``), as a StateFeedback; a failed tuning raises RuntimeError (each point records
    why)."""
    from wheeliekit.control.state_feedback import StateFeedback

    r = robust_design(spec, base)
    if not r.success:
        raise RuntimeError(f"the robust K did not converge (IPOPT: {r.status}) over robust_box")
    return StateFeedback(np.asarray(r.K, float).copy(), name="robust",
                         meta={"box": {k: list(v) for k, v in r.box.items()}, "scenarios": len(r.scenarios),
                               "objective": r.objective, "J_mean": r.J_mean})
