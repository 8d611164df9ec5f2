"""Success rate of wheelie gains over a population of users.

``n`` users drawn uniformly (seeded) from a box of dotted parameters ({name: (low, high)}), or from
the box widened about its centre by ``widen`` (each half-width × widen, clipped to the parameter's
allowed range: "beyond the box"), each composed and run through a scenario (default the paper's
§5.3 run: rise, θ̇_r = 1 rad/s from 5 s, a 10 N push at 10 s) on the batch simulator under every
law. A run succeeds by ``wheelie_families.verdict``: lifted, no fall, no touchdown, settled lean
and wheel speed at tf.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from wheeliekit.control.state_feedback import StateFeedback
from wheeliekit.models import compose
from wheeliekit.params import WheelieParams, preset
from wheeliekit.robustness.wheelie_families import StabilityCriterion, bands, batch_metrics
from wheeliekit.sim.scenario import Scenario, seed000_scenario
from wheeliekit.sim.wheelie_batch import WheelieBatchOptions, simulate_wheelie_batch

COLUMNS = {"law": ("-", "which K"), "region": ("-", "box, or widened ×w"), "users": ("-", "users drawn"),
           "success": ("-", "users whose run succeeded"), "success_rate": ("%", "success / users"),
           "reasons": ("-", "failure reasons and counts")}


def _allowed(base: WheelieParams, name: str) -> tuple[float, float]:
    """The allowed [low, high] of a dotted field (from its pydantic bounds; ±inf if none)."""
    *parents, leaf = name.split(".")
    node = base
    for key in parents:
        node = getattr(node, key)
    lo, hi = -np.inf, np.inf
    for m in type(node).model_fields[leaf].metadata:
        for attr in ("ge", "gt"):
            if getattr(m, attr, None) is not None:
                lo = max(lo, float(getattr(m, attr)))
        for attr in ("le", "lt"):
            if getattr(m, attr, None) is not None:
                hi = min(hi, float(getattr(m, attr)))
    return lo, hi


def draw_users(box: dict, n: int, seed: int = 0, widen: float = 1.0,
               base: WheelieParams | None = None) -> pd.DataFrame:
    """n uniform points of the box widened by ``widen`` about its centre, clipped to allowed ranges.

    ``box``: {dotted parameter: (low, high)} in the parameters' units; ``seed``: of the random draw;
    ``base``: the parameter set whose bounds clip (default the preset). Returns n rows, one column per
    parameter of ``box``."""
    base = base or preset()
    rng = np.random.default_rng(seed)
    cols = {}
    for name, (lo, hi) in box.items():
        c, h = 0.5 * (lo + hi), 0.5 * (hi - lo) * widen
        a_lo, a_hi = _allowed(base, name)
        cols[name] = rng.uniform(max(c - h, a_lo), min(c + h, a_hi), n)
    return pd.DataFrame(cols)


@dataclass(frozen=True)
class PopulationRun:
    """Per law and region: users, successes and the failure reasons."""

    frame: pd.DataFrame
    """One row per law × region (COLUMNS)."""
    box: dict
    """The box the users were drawn from: {dotted parameter: (low, high)}, in the parameters' units."""
    seed: int
    """The seed of the draw."""

    def to_frame(self) -> pd.DataFrame:
        """A copy of the per law × region rows (columns in COLUMNS)."""
        return self.frame.copy()

    def to_dict(self) -> dict:
        """The rows as plain dicts, the box ({name: [low, high]}), the seed and each column's meaning
        [unit]."""
        return {"rows": self.frame.to_dict(orient="records"), "box": {k: list(v) for k, v in self.box.items()},
                "seed": self.seed, "columns": {k: f"{d} [{u}]" for k, (u, d) in COLUMNS.items()}}


def success_rates(gains: dict, box: dict, n: int = 10_000, widen=(1.0, 1.5), seed: int = 0,
                  torque_max: float | None = None, scenario: Scenario | None = None,
                  base: WheelieParams | None = None, criterion: StabilityCriterion | None = None,
                  options: WheelieBatchOptions | None = None) -> PopulationRun:
    """Success rate [%] of each law of ``gains`` (name → K, x = (φ, φ̇, θ̇)) over n users of each
    widened box.

    ``box``: {dotted parameter: (low, high)}; ``widen``: the factors the box's half-widths are widened
    by (1: the box itself), one region each; ``seed``: of the draw (the same users for every law);
    ``torque_max``: the laws' torque bound [N·m] (None: unbounded); ``scenario``: default the paper's
    §5.3 run; ``base``: the parameter set the users vary (default the preset); ``criterion``: what
    succeeds (default StabilityCriterion()); ``options``: the batch simulator's. Returns a
    PopulationRun."""
    base, scenario = base or preset(), scenario or seed000_scenario()
    criterion = criterion or StabilityCriterion()
    rows = []
    for w in widen:
        points = draw_users(box, n, seed, w, base)
        bodies = [compose(base.replace(**{k: float(v) for k, v in row.items()}))
                  for row in points.to_dict(orient="records")]
        for name, K in gains.items():
            law = StateFeedback(np.asarray(K, float), torque_max=torque_max, name=name)
            run = simulate_wheelie_batch(bodies, law, scenario, options, bands(criterion))
            metrics = batch_metrics(run, criterion)
            reasons = pd.Series([m["reason"].split(" at t =")[0].split(":")[0] for m in metrics
                                 if not m["stable"]]).value_counts()
            ok = sum(m["stable"] for m in metrics)
            rows.append({"law": name, "region": "box" if w == 1.0 else f"widened x{w:g}", "users": n,
                         "success": ok, "success_rate": 100.0 * ok / n,
                         "reasons": "; ".join(f"{k}: {v}" for k, v in reasons.items()) or "-"})
    return PopulationRun(pd.DataFrame(rows), {k: tuple(v) for k, v in box.items()}, seed)
