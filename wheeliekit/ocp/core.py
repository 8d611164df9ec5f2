"""What every optimal-control problem of the package shares: the options of a collocated problem,
one IPOPT set-up (with its primal–dual warm restart), one call that never raises, the solver's
messages, and the result's common fields and failure-aware serialisation.

A problem module (ocp/liftoff.py, ocp/trunk_liftoff.py, ocp/gain_tuning.py, the robust problems)
states its variables, dynamics, constraints and cost; how IPOPT is built, called and reported is here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar, Literal

import casadi as ca
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from wheeliekit.ocp.staged import StagedNLP

if TYPE_CHECKING:
    import pandas as pd

# IPOPT options of a restart from a neighbour's primal–dual solution (measured on a 10 × 10 user
# mass × offset grid, HS N = 100: mu_init 1e-4 → 5.1 iterations, 1e-6 → 4.2; smaller bound pushes
# did not help); everything else as the ordinary solver's. A restart that has not converged in
# WARM_MAX_ITER iterations (they take 4–9) gives up: an infeasible point then costs about 50
# iterations more than a cold solve, not a second full solve (0.9 s at 200 kg)
WARM_IPOPT = {"warm_start_init_point": "yes", "mu_init": 1e-6}
WARM_MAX_ITER = 50
GUESS_DECAY_RATE = 4.0  # 1/s, of the default φ guess φ0·e^(−rate·t): the paper's rise takes about a second

_MESSAGES = {
    "Solve_Succeeded": "optimal solution found",
    "Solved_To_Acceptable_Level": "solved to an acceptable level only",
    "Infeasible_Problem_Detected": "infeasible: no trajectory meets the bounds",
    "Maximum_Iterations_Exceeded": "iteration limit reached before convergence",
    "Restoration_Failed": "restoration phase failed (likely infeasible)",
}


class CollocationOptions(BaseModel):
    """Transcription, mesh, time and actuator bounds and solver settings of a collocated lift-off
    (SI units); a problem's own options add to these."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    method: Literal["trapezoidal", "hermite-simpson", "radau"] = Field(
        "hermite-simpson", description="collocation scheme")
    nodes: int = Field(100, ge=4, le=5000, description="mesh intervals N (after lift-off)")
    radau_degree: int = Field(3, ge=1, le=9, description="LGR points per interval")
    tf_max: float = Field(5.0, gt=0.0, le=60.0, description="upper bound on tf [s]")
    tf_min: float = Field(0.5, gt=0.0, le=60.0, description="lower bound on tf [s] when free")
    free_tf: bool = Field(True, description="tf a decision variable in [tf_min, tf_max]")
    torque_max: float | None = Field(None, gt=0.0, description="|τ| bound [N·m] (saturation)")
    phi_ddot_max: float | None = Field(None, gt=0.0, description="|φ̈| bound [rad/s²] (comfort)")
    tol: float = Field(1e-8, gt=0.0, le=1e-2, description="IPOPT tolerance")
    max_iter: int = Field(3000, ge=1, description="IPOPT iteration limit")
    rise_fraction: float = Field(0.05, gt=0.0, lt=1.0,
                                 description="rise ends when |φ| first reaches this fraction of φ0")

    @model_validator(mode="after")
    def _tf_order(self):
        if self.free_tf and self.tf_min > self.tf_max:
            raise ValueError(f"tf_min = {self.tf_min} must not exceed tf_max = {self.tf_max}")
        return self


def ipopt_options(tol: float = 1e-8, max_iter: int = 3000, exact_bounds: bool = True) -> dict:
    """IPOPT's options for every problem: quiet, ``tol``, ``max_iter``; ``exact_bounds`` keeps the
    variables' bounds (tf, |τ|) exactly at the solution (honor_original_bounds)."""
    out = {"print_level": 0, "sb": "yes", "tol": tol, "max_iter": max_iter}
    return {**out, "honor_original_bounds": "yes"} if exact_bounds else out


def ipopt_solver(name: str, nlp: dict, ipopt: dict, **extra) -> ca.Function:
    """An IPOPT nlpsol called ``name`` for ``nlp`` ({x, f, g, p}) that reports failures
    as statuses, not errors; ``ipopt`` the IPOPT options (``ipopt_options``), ``extra``
    further nlpsol options (e.g. shared derivative functions)."""
    return ca.nlpsol(name, "ipopt", nlp, {"ipopt": ipopt, "print_time": False, "error_on_fail": False, **extra})


def warm_restart_solver(name: str, solver: ca.Function, nlp: dict, ipopt: dict, max_iter: int) -> ca.Function:
    """The NLP ``nlp`` of ``solver``, called ``name``, with the IPOPT options ``ipopt``
    plus the warm-start ones (WARM_IPOPT) and at most min(``max_iter``, WARM_MAX_ITER)
    iterations; reuses ``solver``'s derivative functions (a fraction of a build)."""
    shared = {"grad_f": solver.get_function("nlp_grad_f"), "jac_g": solver.get_function("nlp_jac_g"),
              "hess_lag": solver.get_function("nlp_hess_l")}
    return ipopt_solver(name, nlp, {**ipopt, **WARM_IPOPT, "max_iter": min(max_iter, WARM_MAX_ITER)}, **shared)


@dataclass(frozen=True)
class IpoptOutcome:
    """One IPOPT call: the decision vector ``w`` (the start x0 after an evaluation
    error), the ``solution`` {x, lam_x, lam_g} for warm restarts (None after an error),
    IPOPT's ``status``, whether it ended in ``success``, a one-line ``message``, its
    ``iterations`` (−1 after an error) and the wall time ``elapsed_s`` [s]."""

    w: np.ndarray
    solution: dict | None
    status: str
    success: bool
    message: str
    iterations: int
    elapsed_s: float


def call_ipopt(solver: ca.Function, x0, lbx, ubx, lbg, ubg, p, duals: dict | None = None) -> IpoptOutcome:
    """One IPOPT solve by ``solver`` that never raises: from ``x0`` (and from ``duals``
    {lam_x, lam_g} too when given) within the variable bounds ``lbx``, ``ubx`` and the
    constraint bounds ``lbg``, ``ubg``, with the NLP's parameter vector ``p``. Returns
    an IpoptOutcome; an evaluation error (NaN, Inf) inside IPOPT comes back as status
    "error" with the start x0."""
    start = time.perf_counter()
    given = {"lam_x0": duals["lam_x"], "lam_g0": duals["lam_g"]} if duals is not None else {}
    try:
        sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p, **given)
        stats = solver.stats()
        status, success = stats.get("return_status", "unknown"), bool(stats.get("success"))
        w = np.asarray(sol["x"]).ravel()
        solution = {"x": w, "lam_x": np.asarray(sol["lam_x"]).ravel(), "lam_g": np.asarray(sol["lam_g"]).ravel()}
        return IpoptOutcome(w, solution, status, success, solver_message(status), int(stats.get("iter_count", -1)),
                            time.perf_counter() - start)
    except RuntimeError as exc:
        return IpoptOutcome(np.asarray(x0, dtype=float), None, "error", False, str(exc).splitlines()[0], -1,
                            time.perf_counter() - start)


def solver_message(status: str) -> str:
    """A one-line reading of IPOPT's return status."""
    return f"IPOPT {status}: {_MESSAGES.get(status, 'see IPOPT documentation')}"


class ConstraintRows:
    """An NLP's constraint vector built block by block: ``add(name, expressions)`` in order;
    ``sizes`` (name → rows) for ``constraint_bounds``, ``vector()`` the stacked g, ``staged(w, p)``
    the same rows as a StagedNLP (each block's expressions its instances)."""

    def __init__(self):
        self._blocks: list[tuple[str, list[ca.SX]]] = []

    def add(self, name: str, exprs) -> None:
        """Append the block ``name``: the expressions ``exprs`` (empty: zero rows)."""
        self._blocks.append((name, [ca.SX(e) for e in exprs]))

    @property
    def sizes(self) -> dict:
        """name → number of rows, in the order added."""
        return {name: sum(e.numel() for e in exprs) for name, exprs in self._blocks}

    def vector(self) -> ca.SX:
        """Every block stacked, in the order added."""
        rows = [e for _, exprs in self._blocks for e in exprs]
        return ca.vertcat(*rows) if rows else ca.SX(0, 1)

    def staged(self, w: ca.SX, p: ca.SX) -> StagedNLP:
        """A StagedNLP over decision vector ``w`` and parameters ``p`` with these rows, in order."""
        staged = StagedNLP(w, p)
        for _, exprs in self._blocks:
            staged.add_rows(exprs)
        return staged


def constraint_bounds(sizes: dict, rows: dict) -> tuple[np.ndarray, np.ndarray]:
    """(lbg, ubg) of an NLP's constraint vector laid out as ``sizes`` (name → row count, in order):
    each named block gets its (low, high) from ``rows``; the block "peak" is the epigraph of a peak
    objective, τ − s ≤ 0 in its first half and τ + s ≥ 0 in its second."""
    lbg, ubg = [], []
    for name, size in sizes.items():
        if name == "peak":
            half = size // 2
            lbg += [np.full(half, -np.inf), np.zeros(half)]
            ubg += [np.zeros(half), np.full(half, np.inf)]
            continue
        lo, hi = rows[name]
        lbg.append(np.full(size, lo))
        ubg.append(np.full(size, hi))
    return np.concatenate(lbg), np.concatenate(ubg)


def decay_guess(phi0: float, t: np.ndarray, rate: float = GUESS_DECAY_RATE) -> tuple[np.ndarray, np.ndarray]:
    """The default guess of a lift-off's frame angle from ``phi0`` φ0 [rad]:
    φ = φ0·e^(−rate·t) [rad] and its rate φ̇ [rad/s] at the times ``t`` [s] from
    lift-off, ``rate`` [1/s]."""
    phi = phi0 * np.exp(-rate * np.asarray(t, dtype=float))
    return phi, -rate * phi


def json_safe(value):
    """A value for JSON: a non-finite float becomes None, tuples become lists (recursively)."""
    if isinstance(value, tuple):
        return [json_safe(v) for v in value]
    return None if isinstance(value, float) and not np.isfinite(value) else value


class TableField:
    """A result's table attribute ``name`` that may be given as {column: array}: read,
    it is a DataFrame (built on the first read and kept). A data descriptor, so a frozen
    dataclass's ``__init__`` stores through it."""

    def __init__(self, name: str):
        self._slot = f"_{name}_table"

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        value = obj.__dict__.get(self._slot)
        if isinstance(value, dict):
            import pandas as pd

            value = obj.__dict__[self._slot] = pd.DataFrame(value)
        return value

    def __set__(self, obj, value) -> None:
        obj.__dict__[self._slot] = value


@dataclass(frozen=True, kw_only=True)
class OcpResult:
    """What every solve reports beside its own numbers: IPOPT's status, whether it succeeded, its
    message, iterations and wall time [s], the transcription, the options and a sampled trajectory.

    Each problem's result adds its numbers and names, as class attributes, the ones that are results
    (``SOLUTION_FIELDS``: None in ``to_dict`` when the solve failed) and the frame ``to_frame`` gives
    (``FRAME``: the trajectory, or the scenarios of a problem over many users). When ``success`` is
    False the numbers are IPOPT's last iterate, kept for diagnosis and warm starts; ``solution_dict``
    gives them only under ``last_iterate``, never as results."""

    SOLUTION_FIELDS: ClassVar[tuple[str, ...]] = ()
    FRAME: ClassVar[str] = "trajectory"
    REPORT_FIELDS: ClassVar[tuple[str, ...]] = ("status", "success", "message", "method", "nodes",
                                                "solve_time_s", "iterations")

    status: str
    """IPOPT's return status ("error" after an evaluation error)."""
    success: bool
    """Whether IPOPT converged."""
    message: str
    """A one-line reading of the status."""
    method: str
    """The transcription: "trapezoidal", "hermite-simpson" or "radau"."""
    nodes: int
    """Mesh intervals N of the transcription (the options' ``nodes``) [-]."""
    solve_time_s: float
    """IPOPT's wall time [s] (after a failed warm restart: both attempts)."""
    iterations: int
    """IPOPT's iterations (after a failed warm restart: both; −1: evaluation error)."""
    options: dict
    """The problem's options, as their ``model_dump()``."""
    # the sampled trajectory: given as a DataFrame, or as {column: array} that becomes one on first
    # read (TableField), so that a result only printed as numbers never imports pandas
    trajectory: pd.DataFrame | dict | None = field(repr=False)
    """The sampled trajectory (columns: the problem's column dictionary), or None."""

    def to_frame(self) -> pd.DataFrame:
        """The result's table (a copy): the sampled trajectory, or what ``FRAME`` names; its columns'
        units are the problem's column dictionary."""
        return getattr(self, self.FRAME).copy()

    def trajectory_column(self, name: str) -> np.ndarray:
        """The trajectory's column ``name`` as an array (its unit: the problem's column dictionary), read
        from the raw columns when the frame was never built, so that it needs no pandas."""
        raw = self.__dict__.get("_trajectory_table")
        return np.asarray(raw[name] if isinstance(raw, dict) else self.trajectory[name].to_numpy(), float)

    def solution_dict(self, keys, solution_fields=None) -> dict:
        """``keys`` and the report's fields as JSON-safe values; a failed solve has None for each of
        ``solution_fields`` (default ``SOLUTION_FIELDS``) and their raw values under ``last_iterate``."""
        solution_fields = self.SOLUTION_FIELDS if solution_fields is None else solution_fields
        out = {k: json_safe(getattr(self, k)) for k in dict.fromkeys((*keys, *self.REPORT_FIELDS))}
        if not self.success:
            out.update({"last_iterate": {k: out[k] for k in solution_fields}, **dict.fromkeys(solution_fields)})
        return out


# set after the dataclass is made, so that the field stays required (no default) while reads go
# through the descriptor
OcpResult.trajectory = TableField("trajectory")
