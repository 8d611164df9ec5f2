"""Controller design (LQR, pole placement, sliding mode, discretisation) and control laws.

The names below are imported on first use, so a command that needs only a state feedback does not
pay for SciPy's linear algebra (``lqr``'s Riccati solver)."""

from importlib import import_module

__all__ = ["StateFeedback", "bryson", "lqr"]
_HOMES = {"StateFeedback": "wheeliekit.control.state_feedback", "bryson": "wheeliekit.control.lqr",
          "lqr": "wheeliekit.control.lqr"}


def __getattr__(name: str):
    """``StateFeedback``, ``bryson`` and ``lqr`` from their modules, on first use."""
    if name in _HOMES:
        return getattr(import_module(_HOMES[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
