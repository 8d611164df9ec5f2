"""Direct-collocation transcriptions and the problems built on them."""

from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem, LiftoffResult, solve_liftoff

__all__ = ["LiftoffOptions", "LiftoffProblem", "LiftoffResult", "solve_liftoff"]
