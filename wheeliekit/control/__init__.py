"""Controller design (LQR, pole placement, sliding mode, discretisation) and control laws."""

from wheeliekit.control.lqr import bryson, lqr
from wheeliekit.control.state_feedback import StateFeedback

__all__ = ["StateFeedback", "bryson", "lqr"]
