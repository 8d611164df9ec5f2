"""Operating modes of the self-balancing chair (seed 001 §5.1, eqs 5.1–5.6).

Full state x = (v, ω, θ̇3, θ3) (eq 4.62). Each mode feeds back a subset of x and integrates the
error of some outputs: Freerun drops v and integrates ω and θ3; Indoor integrates ω; Joystick
integrates v and ω.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wheeliekit.errors import UnknownNameError

STATE_NAMES = ("v", "omega", "dtheta3", "theta3")


@dataclass(frozen=True)
class Mode:
    """An operating mode of seed 001 (Freerun, Indoor, Joystick): the fed-back states, the integrated outputs
    and where the thesis defines it."""

    name: str
    """The mode's name: ``freerun``, ``indoor`` or ``joystick``."""
    states: tuple[int, ...]
    """Indices into x = (v, ω, θ̇3, θ3) of the fed-back states."""
    outputs: tuple[int, ...]
    """Indices into x of the outputs whose error is integrated (the rows of C)."""
    where: str
    """Where the thesis defines the mode (its equation) and what it integrates."""

    @property
    def C(self) -> np.ndarray:
        """Output matrix over the fed-back states (eqs 5.1–5.3)."""
        return np.array([[1.0 if s == o else 0.0 for s in self.states] for o in self.outputs])

    def state_names(self) -> list[str]:
        """Names of the fed-back states (from STATE_NAMES), in the order of ``states``."""
        return [STATE_NAMES[i] for i in self.states]

    def output_names(self) -> list[str]:
        """Names of the outputs whose error is integrated (the rows of C), in the order of ``outputs``."""
        return [STATE_NAMES[i] for i in self.outputs]


MODES = {
    "freerun": Mode("freerun", (1, 2, 3), (1, 3), "eq 5.1: v not fed back; ξ = (ω, θ3)"),
    "indoor": Mode("indoor", (0, 1, 2, 3), (1,), "eq 5.2: ξ = ω"),
    "joystick": Mode("joystick", (0, 1, 2, 3), (0, 1), "eq 5.3: ξ = (v, ω)"),
}


def mode(name: str) -> Mode:
    """The operating mode by name (freerun, indoor, joystick); an unknown name is refused (UnknownNameError)."""
    if name not in MODES:
        raise UnknownNameError("mode", name, list(MODES))
    return MODES[name]
