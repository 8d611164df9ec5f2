"""How each row of the reproduction table is judged: the published value's kind, the tolerance (the
one the tests use for that number, from here), and the verdict.

Verdicts: ``within`` (the tolerance holds, judged by kind: a lower bound is met by any value above
it, an upper bound by any value below it), ``explained`` (outside it, or not comparable, for a
reason stated on the row and explained in docs/explanations/seed000.md and seed001.md), ``differs`` (outside it, no row-level
explanation). Tests import ``TOLERANCES`` so the report and the tests cannot disagree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

KINDS = ("value", "lower-bound", "upper-bound", "approximate", "derived")
VERDICTS = ("within", "explained", "differs")


@dataclass(frozen=True)
class Tolerance:
    """|ours/published − 1| ≤ rel, or |ours − published| ≤ abs, or low ≤ ours ≤ high (a range)."""

    rel: float | None = None
    abs: float | None = None
    low: float | None = None
    high: float | None = None
    scale: str = ""
    """``"of max|printed|"``: ``abs`` is a fraction of the matrix's largest printed
    entry ("": an unscaled ``abs``)."""
    test: str = ""
    """The test that asserts it ("": the report's own, no test judges the row)."""

    def text(self, unit: str = "") -> str:
        """The tolerance as the reproduction table shows it: a range, ±a share of max|printed|, ±a
        percentage or ±an absolute value in ``unit``."""
        unit = "" if unit in ("", "-") else f" {unit}"
        if self.low is not None or self.high is not None:
            return f"{self.low:g}–{self.high:g}{unit}"
        if self.scale:
            return f"±{self.abs:g}·max|printed|"
        if self.rel is not None:
            return f"±{100 * self.rel:g} %"
        return f"±{self.abs:g}{unit}"

    def holds(self, published: float, ours: float, kind: str = "value", max_printed: float | None = None) -> bool:
        """Whether ``ours`` meets ``published``: a lower or upper bound by its side alone, any other kind by
        this tolerance (``max_printed``: the matrix's largest printed entry, for a scaled one); a missing
        or non-finite value never does."""
        if ours is None or not math.isfinite(ours):
            return False
        if kind == "lower-bound":
            return ours >= published
        if kind == "upper-bound":
            return ours <= published
        if self.low is not None or self.high is not None:
            return (self.low is None or ours >= self.low) and (self.high is None or ours <= self.high)
        if self.scale:
            return abs(ours - published) <= self.abs * (max_printed or abs(published)) + 1e-12
        if self.rel is not None:
            return abs(ours - published) <= self.rel * abs(published)
        return abs(ours - published) <= self.abs


# Seed 000, by the quantity's name in the reproduction table (tests/ocp, tests/robustness, tests/models).
TOLERANCES = {
    "M_user_frame": Tolerance(rel=1e-6, test="tests/models/test_composition.py"),
    "dx_cg": Tolerance(rel=0.01, test="tests/models/test_composition.py"),
    "h_cg": Tolerance(rel=0.01, test="tests/models/test_composition.py"),
    "accel_liftoff": Tolerance(rel=0.01, test="tests/models/test_liftoff_torque.py"),
    "tau_liftoff": Tolerance(rel=0.01, test="tests/models/test_liftoff_torque.py"),
    "tau_liftoff per +5 cm offset": Tolerance(rel=0.15, test="tests/models/test_liftoff_torque.py"),
    "J": Tolerance(rel=0.03, test="tests/ocp/test_liftoff.py"),
    "peak_torque": Tolerance(rel=0.10, test="tests/ocp/test_liftoff.py"),
    "rise_time": Tolerance(low=0.4, high=1.2, test="tests/ocp/test_liftoff.py"),
    "t_final": Tolerance(abs=1e-6, test="tests/ocp/test_liftoff.py"),
    "closed-loop J with the paper's K": Tolerance(rel=0.01, test="tests/ocp/test_gain_tuning.py"),
    "tuned J / open-loop J": Tolerance(low=1.0, high=1.06, test="tests/ocp/test_gain_tuning.py"),
    "tuned K1": Tolerance(rel=0.05, test="tests/ocp/test_gain_tuning.py"),
    "tuned K2": Tolerance(rel=0.05, test="tests/ocp/test_gain_tuning.py"),
    "tuned K3": Tolerance(rel=0.15, test="tests/ocp/test_gain_tuning.py"),
}
# Seed 001 Tables 6.1–6.3: the absolute tolerance tests/robustness/test_balance_tables.py uses for
# PI Freerun's chassis tilt, applied to every cell; Table 6.4: the report's own (no test judges a
# Table 6.4 cell against its print; the tests check the thesis's orderings).
OPERATING_LIMIT = Tolerance(abs=0.02, test="tests/robustness/test_balance_tables.py (PI Freerun)")
ROBUSTNESS_LIMIT = Tolerance(rel=0.10)
# Open-loop poles of the calibrated derived model beside eqs 4.66–4.73: the report's own.
POLES = Tolerance(rel=0.05)


def design_tolerance(fraction: float) -> Tolerance:
    """A seed 001 design entry's tolerance (control.balance_reproduction.TOLERANCES):
    ``fraction`` of the matrix's largest printed entry."""
    return Tolerance(abs=fraction, scale="of max|printed|", test="tests/control/test_balance_designs.py")


def verdict(published: float, ours: float, kind: str, tol: Tolerance | None, explanation: str = "",
            within: bool | None = None) -> str:
    """within / explained / differs; ``within`` overrides the check (a design entry's own verdict).

    ``ours`` is judged against ``published`` by ``tol`` as Tolerance.holds does for
    ``kind`` (no ``tol``: never within); a row that is not within is explained when
    ``explanation`` is given."""
    ok = within if within is not None else (tol is not None and tol.holds(published, ours, kind))
    if ok:
        return "within"
    return "explained" if explanation else "differs"
