"""Calibration of the one value the seed does not pin down: the upper-body inertia factor.

The composed inertia (Winter posture + chair frame) gives a minimum effort below the paper's
964.3 N²·s; ``calibrate_jc_scale`` finds the factor on Jc that reproduces it (paper §5.2).
"""

from __future__ import annotations

from dataclasses import dataclass

from scipy.optimize import brentq

from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem
from wheeliekit.params.presets import preset
from wheeliekit.params.wheelie import WheelieParams

PUBLISHED_J = 964.3  # N²·s, seed 000 paper §5.2


@dataclass(frozen=True)
class Calibration:
    """The calibrated Jc factor [-] that makes J equal the target [N²·s], beside J at the literal Jc, and the
    mesh it was found on."""

    jc_scale: float
    """The calibrated factor on Jc (``reading.jc_scale``) [-]."""
    J: float
    """Minimum effort at the calibrated factor [N²·s]."""
    J_literal: float
    """Minimum effort at jc_scale = 1 [N²·s]."""
    target: float
    """The effort calibrated to [N²·s]."""
    method: str
    """The transcription it was found with."""
    nodes: int
    """The mesh's intervals N [-]."""

    def to_dict(self) -> dict:
        """Every field: jc_scale [-], J and J_literal [N²·s], the target [N²·s], the method and the mesh's
        nodes."""
        return dict(self.__dict__)


def calibrate_jc_scale(base: WheelieParams | None = None, target: float = PUBLISHED_J,
                       options: LiftoffOptions | None = None, bracket=(0.5, 3.0),
                       xtol: float = 1e-5) -> Calibration:
    """The factor on Jc [-] for which the minimum-effort J equals ``target`` [N²·s]
    (paper §5.2), for the parameter set ``base`` (default the preset agile2009-literal)
    solved with ``options`` (LiftoffOptions; default its defaults): Brent's method over
    the factor in ``bracket`` [-] to ``xtol`` [-]. Returns a Calibration."""
    base = base or preset("agile2009-literal")
    problem = LiftoffProblem(options)
    cost = {}

    def J(scale: float) -> float:
        if scale not in cost:
            cost[scale] = problem.solve(base.replace(**{"reading.jc_scale": scale})).J
        return cost[scale]

    scale = brentq(lambda s: J(s) - target, *bracket, xtol=xtol)
    return Calibration(scale, J(scale), J(1.0), target, problem.options.method,
                       problem.options.nodes)
