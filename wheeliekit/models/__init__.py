"""Plant dynamics, written once, symbolically (CasADi), as f(x, u, p, w)."""

from wheeliekit.models.composition import PARAM_NAMES, WheelieBody, compose

__all__ = ["PARAM_NAMES", "WheelieBody", "compose"]
