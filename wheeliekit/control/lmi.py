"""Linear matrix inequalities as cvxpy problems with parameters, built once per shape and re-solved.

A family of LMIs (a common Lyapunov matrix, an invariant ellipsoid, a robust synthesis) is written
once in cvxpy with ``cp.Parameter`` for its data — the systems' matrices, the decay rate, the
margins — in disciplined parametrized form (DPP), so cvxpy compiles it to conic data once and every
later solve only substitutes the parameters' values. ``cached`` keeps one ``LMIProblem`` per shape
key (family, sizes, number of systems) in the process; ``LMIProblem.solve`` sets the values and asks
Clarabel. No status is trusted by the callers: each answer is re-checked in NumPy where it is used.

Compiling a shape takes 0.02–0.8 s (the 104-LMI invariant ellipsoids the most), and a command or a
sweep worker meets up to twenty shapes; so each compiled problem is also kept in the machine's cache
(``machine_cache``, folder ``cvxpy-<version>``), keyed by the shape, the wheeliekit version and the
source of the module that builds it, and a later process loads it in milliseconds. A cache file that
cannot be read is rebuilt.
"""

from __future__ import annotations

import hashlib
import pickle
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable

import cvxpy as cp
import numpy as np

from wheeliekit import __version__, machine_cache

SCS_MAX_ITERS = 1000  # the fallback solver's budget: an inaccurate answer fails the NumPy checks anyway
SCS_EPS = 1e-5  # SCS's absolute and relative tolerances

_PROBLEMS: dict[tuple, "LMIProblem"] = {}
BUILDS = {"count": 0}  # LMIProblem constructions in this process (one per shape key)
LOADS = {"count": 0}  # LMIProblems loaded compiled from the machine's cache in this process


@dataclass(frozen=True)
class LMISolution:
    """The outcome of one solve: ``status`` in cvxpy's words (optimal, optimal_inaccurate,
    infeasible, solver_error, ...) and ``values`` (variable name → NumPy array), None when no
    (possibly inaccurate) optimum came back."""

    status: str
    values: dict | None

    @property
    def found(self) -> bool:
        """True when the solver returned a point (optimal or optimal_inaccurate)."""
        return self.values is not None


class LMIProblem:
    """A cvxpy ``Problem`` with its named ``Parameter``s and ``Variable``s, solved with new data.

    Parameters
    ----------
    problem : cp.Problem
        The LMIs and objective, every datum a parameter (the problem must be DPP).
    parameters : dict
        name → ``cp.Parameter`` (or a list of them, one per system of a family).
    variables : dict
        name → ``cp.Variable`` whose values ``solve`` returns.
    """

    def __init__(self, problem: cp.Problem, parameters: dict, variables: dict):
        if not problem.is_dcp(dpp=True):
            raise ValueError("an LMI problem must be DPP, so that it is compiled once")
        self.problem, self.parameters, self.variables = problem, parameters, variables
        self.store: Path | None = None  # where to keep the compiled problem after its first solve
        BUILDS["count"] += 1

    def solve(self, values: dict, scs_when_inconclusive: bool = False) -> LMISolution:
        """Set the parameters to ``values`` (name → array, or list of arrays for a list of
        parameters) and solve with Clarabel.

        SCS (bounded budget) answers only when Clarabel cannot run (it panics on some badly
        conditioned data) or, with ``scs_when_inconclusive`` (a design that checks its own result),
        when Clarabel ends without a conclusive status. Clarabel's verdict is otherwise final:
        inconclusive means no point. Returns the status and the variables' values."""
        for name, value in values.items():
            target = self.parameters[name]
            for p, v in zip(target, value) if isinstance(target, list) else ((target, value),):
                p.value = np.asarray(v, float).reshape(p.shape)
        try:
            result = self._solve(cp.CLARABEL)
            if result.found or result.status in ("infeasible", "unbounded") or not scs_when_inconclusive:
                return result
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException:  # noqa: B036 — a Rust PanicException is not an Exception
            pass
        try:
            return self._solve(cp.SCS, eps_abs=SCS_EPS, eps_rel=SCS_EPS, max_iters=SCS_MAX_ITERS)
        except Exception as exc:  # noqa: BLE001 — no answer is an answer: nothing is certified
            return LMISolution(f"solver_error: {type(exc).__name__}", None)

    def _solve(self, solver: str, **options) -> LMISolution:
        """One solve from scratch (no solver state kept between solves); a solver's failure to
        converge is returned as status ``solver_error``, a panic is raised. The problem is compiled
        with cvxpy's C++ canonicalisation backend (the first solve of a shape compiles it)."""
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            try:
                self.problem.solve(solver=solver, warm_start=False, canon_backend=cp.CPP_CANON_BACKEND,
                                   **options)
            except cp.error.SolverError:
                return LMISolution("solver_error", None)
            finally:
                self._keep_compiled()
        status = self.problem.status
        if status not in ("optimal", "optimal_inaccurate"):
            return LMISolution(status, None)
        return LMISolution(status, {k: np.array(v.value) for k, v in self.variables.items()})


    def _keep_compiled(self) -> None:
        """Write the compiled problem (cvxpy's parametrized conic program, without the solver's
        own state) to ``store``, once."""
        if self.store is None or self.problem._cache.param_prog is None:
            return
        store, self.store = self.store, None
        solver_state, self.problem._solver_cache = self.problem._solver_cache, {}
        try:
            data = pickle.dumps((self.problem, self.parameters, self.variables), pickle.HIGHEST_PROTOCOL)
        finally:
            self.problem._solver_cache = solver_state
        machine_cache.write_atomically(store, data)
        machine_cache.evict(store.parent, (".pkl",))


@lru_cache(maxsize=None)
def _store_folder() -> Path:
    return machine_cache.folder(f"cvxpy-{cp.__version__}")


@lru_cache(maxsize=None)
def _source_digest(filename: str) -> str:
    try:
        return hashlib.sha256(Path(filename).read_bytes()).hexdigest()
    except OSError:
        return "unreadable"


def _store_path(key: tuple, build: Callable[[], LMIProblem]) -> Path:
    """The cache file of shape ``key`` built by ``build`` (its module's source is part of the key)."""
    text = "\n".join([repr(key), __version__, _source_digest(build.__code__.co_filename)])
    return _store_folder() / f"lmi-{key[0]}-{hashlib.sha256(text.encode()).hexdigest()[:20]}.pkl"


def _load(path: Path) -> LMIProblem | None:
    """The compiled problem kept at ``path``, or None if there is none or it cannot be read."""
    try:
        problem, parameters, variables = pickle.loads(path.read_bytes())
    except FileNotFoundError:
        return None
    except Exception:  # noqa: BLE001 — a damaged or foreign cache file is rebuilt, never trusted
        return None
    loaded = LMIProblem.__new__(LMIProblem)
    loaded.problem, loaded.parameters, loaded.variables, loaded.store = problem, parameters, variables, None
    machine_cache.touch(path)
    LOADS["count"] += 1
    return loaded


def cached(key: tuple, build: Callable[[], LMIProblem]) -> LMIProblem:
    """The process's ``LMIProblem`` for shape ``key`` (a hashable tuple: family, sizes, counts):
    loaded compiled from the machine's cache, else built by ``build()`` (and kept in the cache once
    its first solve has compiled it), the first time the key is asked for."""
    problem = _PROBLEMS.get(key)
    if problem is None:
        path = _store_path(key, build)
        problem = _load(path)
        if problem is None:
            problem = build()
            problem.store = path
        _PROBLEMS[key] = problem
    return problem


def cached_keys() -> list[tuple]:
    """The shape keys of the problems built in this process so far."""
    return list(_PROBLEMS)

