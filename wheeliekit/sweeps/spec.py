"""Study specifications (TOML): plant, task, controllers, modes, scenario, axes, samples, metrics,
limit searches — validated before anything runs.

Example (the shipped study `quick`, wheeliekit/studies/quick.toml)::

    [study]
    name = "quick"
    plant = "balance"            # wheelie | balance
    task = "scenario"            # wheelie: scenario | liftoff | liftoff-torque | robust-tune | stability | curb |
                                 # dynamic-stability; balance: scenario | limits
    controllers = ["lqr"]        # wheelie: paper | tuned | lqr | robust (robust-tune: robust-mean | robust-worst;
                                 # dynamic-stability: also none); balance: pi | lqr | smc | dsmc | robust | scheduled
    modes = ["joystick"]         # balance only
    scenario = "initial-tilt"
    metrics = ["stable", "max_abs_theta3"]

    [[axes]]
    name = "m4"
    values = [60, 80, 100]
    [[axes]]
    name = "l4"
    grid = { start = 0.2, stop = 0.5, num = 4 }
"""

from __future__ import annotations

import hashlib
import json
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from wheeliekit.sweeps.registry import PLANTS, task_of

ROBUST_DEFAULTS = {"robust_box": None, "robust_scenarios": 27, "robust_objective": None}  # unset robust_*
MAX_POINTS = 10_000_000  # points one study may expand to (a study folder holds one SQLite store)
FIRMWARE_OPTIONS_DEFAULTS = {"firmware_ideal": [], "firmware_law": "printed", "firmware_reading": "decimal"}


class Grid(BaseModel):
    """``num`` evenly spaced values from ``start`` to ``stop`` (both included)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, use_attribute_docstrings=True)
    start: float
    """The first value, in the axis's unit."""
    stop: float
    """The last value, in the axis's unit."""
    num: int = Field(ge=1, le=100_000)
    """How many values (1: ``start`` alone)."""

    def values(self) -> list[float]:
        """The grid's values, each rounded to 12 decimals."""
        if self.num == 1:
            return [self.start]
        step = (self.stop - self.start) / (self.num - 1)
        return [round(self.start + k * step, 12) for k in range(self.num)]


class Axis(BaseModel):
    """One swept parameter or task input ``name`` (wheelie: a dotted parameter name such as user.mass;
    balance: a BalanceParams field such as m4): explicit ``values`` or a ``grid``, in its unit."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, use_attribute_docstrings=True)
    name: str
    """The swept parameter (dotted for wheelie, e.g. user.mass) or task input."""
    values: list[float] | None = None
    """The values, in order, in the parameter's unit; or give ``grid``."""
    grid: Grid | None = None
    """Evenly spaced values; or give ``values``."""

    @model_validator(mode="after")
    def _one_of(self):
        if (self.values is None) == (self.grid is None):
            raise ValueError(f"axis {self.name!r}: give exactly one of 'values' or 'grid'")
        if self.values is not None and not self.values:
            raise ValueError(f"axis {self.name!r}: 'values' is empty")
        return self

    def points(self) -> list[float]:
        """The axis's values in order."""
        return list(self.values) if self.values is not None else self.grid.values()


class Sampling(BaseModel):
    """``n`` samples of parameter or input ``ranges`` (name → (low, high), in its unit) by ``method``:
    random (uniform), lhs (Latin hypercube) or sobol (scrambled), from the generator's ``seed``."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, use_attribute_docstrings=True)
    method: Literal["random", "lhs", "sobol"]
    """random: uniform; lhs: Latin hypercube; sobol: scrambled Sobol points."""
    n: int = Field(ge=1, le=10_000_000)
    """How many samples."""
    seed: int = 0
    """The random generator's seed (the same seed gives the same samples)."""
    ranges: dict[str, tuple[float, float]]
    """Each sampled parameter or input → (low, high), in its unit; not empty, low below high."""

    @model_validator(mode="after")
    def _ranges(self):
        if not self.ranges:
            raise ValueError("sampling.ranges is empty")
        for k, (lo, hi) in self.ranges.items():
            if not lo < hi:
                raise ValueError(f"sampling.ranges.{k} = [{lo}, {hi}]: low must be below high")
        return self


class LimitSearch(BaseModel):
    """Bisection for the largest stable value of ``name`` in [low, high] to ``tol``."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, use_attribute_docstrings=True)
    name: str
    """The parameter or input whose largest stable value is searched."""
    low: float
    """The bracket's low end, in its unit (below ``high``)."""
    high: float
    """The bracket's high end, in its unit."""
    tol: float = Field(gt=0.0)
    """The bracket's width at which the bisection stops, in its unit."""

    @model_validator(mode="after")
    def _bracket(self):
        if not self.low < self.high:
            raise ValueError(f"limit: low = {self.low} must be below high = {self.high}")
        return self


class LimitCriterion(BaseModel):
    """[criterion]: what a limits study counts as stable, each field replacing the one of
    ``robustness.balance_limits.BalanceCriterion`` (unset: its default, today's criterion: 10 s,
    |θ̇3| < 0.05 rad/s at the end, fall past 0.5 rad, ±24 V, a 90 % saturation lock). The seed
    states no criterion; these are the readings its text leaves open."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, use_attribute_docstrings=True)
    t_final: float | None = Field(None, gt=0.0, le=600.0, description="duration of each run [s]")
    final_rate: float | None = Field(None, gt=0.0, description="bound on |θ̇3| at the end [rad/s]")
    final_theta3: float | None = Field(None, gt=0.0, description="bound on |θ3| at the end [rad]; "
                                       "unset: any settled angle")
    saturation_lock: float | None = Field(None, gt=0.0, description="share of the last second "
                                          "saturated that counts as locked [-]; above 1: never")
    fall: float | None = Field(None, gt=0.0, le=1.5, description="|θ3| past this is a fall [rad]")
    u_max: float | None = Field(None, gt=0.0, description="the motors' voltage saturation [V]")
    peak_voltage: float | None = Field(None, gt=0.0, description="a run whose largest |u| reaches "
                                       "this is unstable [V]; unset: saturation is allowed")

    def balance_criterion(self):
        """The ``BalanceCriterion`` with the fields given here, the others at their defaults."""
        from wheeliekit.robustness.balance_limits import BalanceCriterion
        return BalanceCriterion(**self.model_dump(exclude_none=True))


class Report(BaseModel):
    """How a study's results are shown, not which points it has (so not part of ``spec_hash``):
    ``map`` names the metric the results page's heat map and summary.csv's pivot show (none: the
    first metric that varies over the points, else the first metric)."""

    model_config = ConfigDict(extra="forbid", use_attribute_docstrings=True)
    map: str | None = None
    """The metric of the heat map and the pivot; none: the first that varies over the points."""


class StudySpec(BaseModel):
    """A whole study (the TOML's [study] table and the tables beside it); ``spec_hash`` identifies it
    in its output folder. Its plant's and task's fields are checked by its Task (``registry.task_of``)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, use_attribute_docstrings=True)
    name: str = Field(min_length=1)
    """The study's name (not empty), recorded in its store."""
    plant: Literal[PLANTS]
    """``wheelie`` (seed 000) or ``balance`` (seed 001)."""
    task: str = "scenario"
    """What each point computes, one of the plant's tasks (``registry.task_names``)."""
    controllers: list[str] = Field(default_factory=lambda: ["lqr"], min_length=1)
    """The controllers each point is run with, those the task allows (``Task.controllers``)."""
    modes: list[str] = Field(default_factory=list)
    """balance: the operating modes (freerun, indoor, joystick), at least one; others: none."""
    conditions: list[str] = Field(default_factory=lambda: ["still"])
    """balance: the speed conditions (still, vmax = 0.5 m/s, wmax = 0.3 rad/s, both), crossed with the modes."""
    scenario: str | None = None
    """The scenario of a scenario task (wheelie or balance scenario); None: the task's default."""
    model: Literal["derived", "derived-fit"] = "derived"
    """balance: the simulated plant (derived: table 4.1's prototype; derived-fit: its lumped inertias
    fitted to eq 4.63), whose parameters the study's values are set on."""
    design_plant: Literal["thesis-linear", "derived", "derived-fit"] | None = None
    """balance: the plant the controllers are designed on (thesis-linear: eq 4.63's printed A, B;
    derived, derived-fit: linearised about the parameters of ``model``); None: ``model``."""
    discrete: float | None = Field(None, gt=0.0, le=0.5)
    """balance: the sampling period Ts [s] of the designed laws, in (0, 0.5]; None: continuous (dsmc: 20 ms)."""
    sensor_noise: float = Field(0.0, ge=0.0, description="σ of additive measurement noise")
    base: dict[str, float] = Field(default_factory=dict)
    """Fixed values of parameters or task inputs (name → value, in its unit), neither swept nor sampled."""
    metrics: list[str] = Field(default_factory=list)
    """The metrics each point keeps, of those its task records; empty: all of them."""
    axes: list[Axis] = Field(default_factory=list)
    """The swept parameters or inputs, crossed as a grid (row-major) in this order."""
    sampling: Sampling | None = None
    """Samples of parameter or input ranges, crossed with the axes' grid."""
    limit: LimitSearch | None = None
    """A bisection per point for the largest stable value of one parameter or input (its metrics:
    LIMIT_METRICS, not the task's)."""
    table: Literal["6.1", "6.2", "6.3", "6.4"] | None = None
    """Task ``limits``: the seed 001 table whose cells are the points."""
    certify: bool = True
    """Task ``limits``: certified limits (LMIs) beside the simulated ones."""
    criterion: LimitCriterion | None = None
    """Task ``limits``: [criterion], what counts as stable (horizon [s], settling bands [rad/s, rad],
    fall [rad], saturation [V]); None: ``BalanceCriterion()``, the shipped tables' criterion."""
    chunk: int = Field(0, ge=0, le=10_000, description="points per chunk; 0 chooses")
    firmware: Literal["appendix-c"] | None = None
    """Balance scenario studies: ``appendix-c`` runs the appendix-C firmware in the loop (sim.firmware)
    instead of the law; None: the law."""
    firmware_law: Literal["printed", "design"] = "printed"
    """printed: the firmware's own PI; design: the point's controller (a sampled law), run by it."""
    firmware_reading: Literal["decimal", "comma"] = "decimal"
    """The printed constants of L3944/L3950 read as decimals, or as C parses them (comma operators)."""
    firmware_ideal: list[str] = Field(default_factory=list)
    """The firmware chain's elements replaced by their ideal (``sim.firmware.CHAIN_ELEMENTS``)."""
    empty_chair: bool = False
    """balance: the chair without its user (m4 = 0), as the prototype was tested."""
    robust_box: dict[str, tuple[float, float]] | None = None
    """wheelie: the box of users the robust K is tuned over, dotted name → (low, high) in its unit;
    None: mass 60–90 kg, stature 1.60–1.90 m, offset −0.05…+0.10 m (``tasks.robust_k.DEFAULT_BOX``)."""
    robust_scenarios: int = Field(27, ge=1, le=400)
    """wheelie: S, the users of the box in the robust tuning's NLP [-]."""
    robust_objective: Literal["mean", "worst"] | None = None
    """wheelie: the robust tuning's objective, the mean or the worst ∫τ² [N²·s] over the S users; None: mean."""
    description: str = ""
    """A line saying what the study is for (shown by ``wheeliekit studies``)."""
    report: Report | None = Field(None, description="[report]: how the results are shown (map = METRIC)")

    @model_validator(mode="after")
    def _consistent(self):
        """The fields every study shares are checked here; the plant's and task's by its Task."""
        task = task_of(self)
        for c in self.controllers:
            if c not in task.controllers:
                raise ValueError(f"controllers: {c!r} is not allowed for plant {self.plant!r}"
                                 f"{' and task ' + self.task if task.own_controllers else ''}; "
                                 f"expected one of {', '.join(task.controllers)}")
        task.validate(self)
        names = [a.name for a in self.axes]
        if len(set(names)) != len(names):
            raise ValueError(f"axes: a name appears twice in {names}")
        task.check_layout(self)
        task.check_options(self)
        if self.report is not None and self.report.map is not None:
            recorded = self.metrics or task.metric_names(self)
            if self.report.map not in recorded:
                raise ValueError(f"report.map: {self.report.map!r} is not a metric this study records; "
                                 f"expected one of {', '.join(recorded)}")
        if self.criterion is not None and self.task != "limits":
            raise ValueError("criterion: only a limits study (task = \"limits\") has a stability criterion")
        if self.firmware is None and any(getattr(self, k) != v for k, v in FIRMWARE_OPTIONS_DEFAULTS.items()):
            raise ValueError("firmware_law, firmware_reading and firmware_ideal need firmware = \"appendix-c\"")
        self._robust_consistent(task)
        self._each_parameter_once()
        return self

    def _robust_consistent(self, task) -> None:
        """robust_* belong to a study whose task tunes a robust K (controller "robust", task robust-tune)."""
        given = [k for k, v in ROBUST_DEFAULTS.items() if getattr(self, k) != v]
        if given and not task.uses_robust_k(self):
            raise ValueError(f"{given[0]}: only a wheelie study with controller \"robust\" or task "
                             "\"robust-tune\" tunes a robust K")
        task.check_robust(self)
        if self.robust_box is not None:
            if not self.robust_box:
                raise ValueError("robust_box is empty; give at least one \"user.mass\" = [low, high]")
            for k, (lo, hi) in self.robust_box.items():
                if not lo < hi:
                    raise ValueError(f"robust_box.{k} = [{lo}, {hi}]: low must be below high")

    def _each_parameter_once(self) -> None:
        """A parameter is an axis, a sampling range or a fixed base value — only one of them."""
        places = {}
        for where, names in (("[[axes]]", [a.name for a in self.axes]),
                             ("[sampling] ranges", list(self.sampling.ranges) if self.sampling else []),
                             ("base", list(self.base))):
            for name in names:
                if name in places:
                    raise ValueError(f"{name!r} is given both in {places[name]} and in {where}; "
                                     "give each parameter in one place")
                places[name] = where

    def parameter_names(self) -> list[str]:
        """The names the study sets on the plant or as inputs: axes, sampling ranges, then base."""
        names = [a.name for a in self.axes] + list((self.sampling.ranges if self.sampling else {}))
        return names + list(self.base)

    def canonical(self) -> str:
        """The spec as sorted JSON, without robust_* left at their defaults and without [report]
        (what spec_hash hashes)."""
        data = self.model_dump(mode="json")
        data.pop("report", None)  # how the results are shown: the same points, the same study
        if data.get("criterion") is None:  # unset, it stays out of the hash (the default criterion)
            data.pop("criterion", None)
        for k, v in ROBUST_DEFAULTS.items():  # unset, they stay out of the hash
            if data.get(k) == v:
                data.pop(k)
        return json.dumps(data, sort_keys=True)

    @property
    def spec_hash(self) -> str:
        """The study's identity in its folder: 16 hex digits of the canonical form's sha256."""
        return hashlib.sha256(self.canonical().encode()).hexdigest()[:16]
