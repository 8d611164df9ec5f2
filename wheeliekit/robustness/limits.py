"""Limit searches: the largest value of a parameter or initial condition that stays stable."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Limit:
    """A bisected stability limit: the largest stable value, whether the bracket's ends were stable, the
    evaluations, the bracket and its tolerance."""

    value: float
    """Largest value found stable (the bracket's low end if none was) [units of the searched value]."""
    stable_at_low: bool
    """Whether the bracket's low end was stable (False: ``value`` is that end, not a limit)."""
    stable_at_high: bool
    """Whether the bracket's high end was stable (True: ``value`` is that end, the limit lies beyond)."""
    evaluations: int
    """How many times the stability test was run [-]."""
    bracket: tuple[float, float]
    """The searched (low, high) [units of the searched value]."""
    tol: float
    """Tolerance: the bisection stops once its bracket is at most this wide [units of the searched value]."""

    def to_dict(self) -> dict:
        """The limit (units of the searched value), whether the bracket's ends were stable and the evaluations."""
        return {"limit": self.value, "stable_at_low": self.stable_at_low,
                "stable_at_high": self.stable_at_high, "evaluations": self.evaluations}


def bisect_limit(is_stable: Callable[[float], bool], low: float, high: float, tol: float) -> Limit:
    """Bisection for the boundary between stable (at ``low``) and unstable (at ``high``), to ``tol``
    (all three in the searched value's unit); ``is_stable(value)`` is the stability test.

    If ``high`` is stable the limit is ``high`` (the bracket is too small); if ``low`` is
    unstable the limit is ``low`` and stable_at_low is False. Returns a Limit."""
    n = 2
    ok_low, ok_high = is_stable(low), is_stable(high)
    if ok_high or not ok_low:
        return Limit(high if ok_high else low, ok_low, ok_high, n, (low, high), tol)
    a, b = low, high
    while b - a > tol:
        mid = 0.5 * (a + b)
        n += 1
        if is_stable(mid):
            a = mid
        else:
            b = mid
    return Limit(a, True, False, n, (low, high), tol)


def censored_text(value, censored: str):
    """A value at its search's edge as text ("≥ 3.0 (search bound)", "≤ 80.0 (search bound)") —
    censored, never a result; anything not censored is returned unchanged."""
    if censored not in ("upper", "lower"):
        return value
    text = f"{float(value):.4g}"
    text = text if any(ch in text for ch in ".e") else f"{text}.0"
    return f"{'≥' if censored == 'upper' else '≤'} {text} (search bound)"
