"""Study specifications (TOML): plant, task, controllers, modes, scenario, axes, samples, metrics,
limit searches — validated before anything runs.

Example (the shipped study `quick`, wheeliekit/studies/quick.toml)::

    [study]
    name = "quick"
    plant = "balance"            # wheelie | balance
    task = "scenario"            # wheelie: scenario | liftoff | liftoff-torque | robust-tune; balance: scenario | limits
    controllers = ["lqr"]        # wheelie: paper | tuned | lqr | robust (robust-tune: robust-mean | robust-worst);
                                 # balance: pi | lqr | smc | dsmc | robust | scheduled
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
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from wheeliekit.errors import ConfigError
from wheeliekit.params.toml_io import read_toml

PLANT_TASKS = {"wheelie": ("scenario", "liftoff", "liftoff-torque", "robust-tune"), "balance": ("scenario", "limits")}
CONTROLLERS = {"wheelie": ("paper", "tuned", "lqr", "robust"),
               "balance": ("pi", "lqr", "smc", "dsmc", "robust", "scheduled")}
# task "robust-tune": each point tunes one K over a box of users, with this objective
ROBUST_TUNE_CONTROLLERS = ("robust-mean", "robust-worst")
ROBUST_DEFAULTS = {"robust_box": None, "robust_scenarios": 27, "robust_objective": None}
MODES = ("freerun", "indoor", "joystick")
WHEELIE_SCENARIOS = ("seed000", "rise", "sensor-offset")
BALANCE_SCENARIOS = ("trajectory", "chassis-pulses", "terrain-pulses", "terrain-noise", "slopes",
                     "push-50N", "initial-tilt")
BALANCE_INITIAL = ("theta3_0", "theta4", "alpha4")  # limit-search targets besides parameters
MAX_POINTS = 10_000_000  # points one study may expand to (a study folder holds one SQLite store)
CONDITIONS = {"still": (0.0, 0.0), "vmax": (0.5, 0.0), "wmax": (0.0, 0.3), "both": (0.5, 0.3)}


class Grid(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    start: float
    stop: float
    num: int = Field(ge=1, le=100_000)

    def values(self) -> list[float]:
        if self.num == 1:
            return [self.start]
        step = (self.stop - self.start) / (self.num - 1)
        return [round(self.start + k * step, 12) for k in range(self.num)]


class Axis(BaseModel):
    """One swept parameter: explicit ``values`` or a ``grid``."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    name: str
    values: list[float] | None = None
    grid: Grid | None = None

    @model_validator(mode="after")
    def _one_of(self):
        if (self.values is None) == (self.grid is None):
            raise ValueError(f"axis {self.name!r}: give exactly one of 'values' or 'grid'")
        if self.values is not None and not self.values:
            raise ValueError(f"axis {self.name!r}: 'values' is empty")
        return self

    def points(self) -> list[float]:
        return list(self.values) if self.values is not None else self.grid.values()


class Sampling(BaseModel):
    """Random, Latin-hypercube or Sobol samples of parameter ranges, with a seed."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    method: Literal["random", "lhs", "sobol"]
    n: int = Field(ge=1, le=10_000_000)
    seed: int = 0
    ranges: dict[str, tuple[float, float]]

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

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    name: str
    low: float
    high: float
    tol: float = Field(gt=0.0)

    @model_validator(mode="after")
    def _bracket(self):
        if not self.low < self.high:
            raise ValueError(f"limit: low = {self.low} must be below high = {self.high}")
        return self


class StudySpec(BaseModel):
    """A whole study; ``spec_hash`` identifies it in its output folder."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    name: str = Field(min_length=1)
    plant: Literal["wheelie", "balance"]
    task: str = "scenario"
    controllers: list[str] = Field(default_factory=lambda: ["lqr"], min_length=1)
    modes: list[str] = Field(default_factory=list)
    conditions: list[str] = Field(default_factory=lambda: ["still"])
    scenario: str | None = None
    model: Literal["derived", "derived-fit"] = "derived"  # balance: the simulated plant
    design_plant: Literal["thesis-linear", "derived", "derived-fit"] | None = None
    discrete: float | None = Field(None, gt=0.0, le=0.5)
    sensor_noise: float = Field(0.0, ge=0.0, description="σ of additive measurement noise")
    base: dict[str, float] = Field(default_factory=dict)
    metrics: list[str] = Field(default_factory=list)
    axes: list[Axis] = Field(default_factory=list)
    sampling: Sampling | None = None
    limit: LimitSearch | None = None
    table: Literal["6.1", "6.2", "6.3", "6.4"] | None = None  # task "limits": seed 001's tables
    certify: bool = True  # task "limits": certified limits beside the simulated ones (LMIs)
    chunk: int = Field(0, ge=0, le=10_000, description="points per task; 0 chooses")
    # balance scenario studies: the appendix-C firmware in the loop (sim.firmware) instead of the law
    firmware: Literal["appendix-c"] | None = None
    firmware_law: Literal["printed", "design"] = "printed"  # design: the point's controller, run by it
    firmware_reading: Literal["decimal", "comma"] = "decimal"  # L3944/L3950: decimal or comma operators
    firmware_ideal: list[str] = Field(default_factory=list)  # chain elements replaced by their ideal
    empty_chair: bool = False  # balance: the chair without its user (m4 = 0), as the prototype was tested
    # wheelie: the box of users the "robust" K is tuned over ({dotted name: [low, high]};
    # none: mass 60–90 kg, stature 1.60–1.90 m, offset −0.05…+0.10 m), its S users and objective
    robust_box: dict[str, tuple[float, float]] | None = None
    robust_scenarios: int = Field(27, ge=1, le=400)
    robust_objective: Literal["mean", "worst"] | None = None  # none: mean
    description: str = ""

    @model_validator(mode="after")
    def _consistent(self):
        tasks = PLANT_TASKS[self.plant]
        if self.task not in tasks:
            raise ValueError(f"task = {self.task!r} is not allowed for plant {self.plant!r}; "
                             f"expected one of {', '.join(tasks)}")
        allowed = ROBUST_TUNE_CONTROLLERS if self.task == "robust-tune" else CONTROLLERS[self.plant]
        for c in self.controllers:
            if c not in allowed:
                raise ValueError(f"controllers: {c!r} is not allowed for plant {self.plant!r}"
                                 f"{' and task robust-tune' if self.task == 'robust-tune' else ''}; "
                                 f"expected one of {', '.join(allowed)}")
        if self.plant == "balance":
            if not self.modes:
                raise ValueError("modes: a balance study needs at least one of " + ", ".join(MODES))
            for m in self.modes:
                if m not in MODES:
                    raise ValueError(f"modes: {m!r} is not allowed; expected one of {', '.join(MODES)}")
            for c in self.conditions:
                if c not in CONDITIONS:
                    raise ValueError(f"conditions: {c!r} is not allowed; expected one of {', '.join(CONDITIONS)}")
        elif self.modes:
            raise ValueError("modes: only balance studies have modes")
        scenarios = WHEELIE_SCENARIOS if self.plant == "wheelie" else BALANCE_SCENARIOS
        if self.task == "scenario":
            if self.scenario is None:
                self.scenario = scenarios[0] if self.plant == "wheelie" else "initial-tilt"
            elif self.scenario not in scenarios:
                raise ValueError(f"scenario = {self.scenario!r} is not allowed; expected one of "
                                 f"{', '.join(scenarios)}")
        names = [a.name for a in self.axes]
        if len(set(names)) != len(names):
            raise ValueError(f"axes: a name appears twice in {names}")
        if self.task == "limits":
            if self.table is None:
                raise ValueError("table: a limits study names the table: 6.1, 6.2, 6.3 or 6.4")
            if self.axes or self.sampling:
                raise ValueError("a limits study has no [[axes]] or [sampling]: the table fixes its cells")
        elif not self.axes and self.sampling is None:
            raise ValueError("a study needs [[axes]] or [sampling]")
        if self.empty_chair and (self.plant != "balance" or "m4" in self.parameter_names()
                                 or (self.limit is not None and self.limit.name == "m4")):
            raise ValueError("empty_chair: a balance study without a user cannot also set or search m4")
        if self.firmware is not None:
            self._firmware_consistent()
        elif self.firmware_ideal or self.firmware_law != "printed" or self.firmware_reading != "decimal":
            raise ValueError("firmware_law, firmware_reading and firmware_ideal need firmware = \"appendix-c\"")
        if self.plant == "balance" and not self.conditions:
            raise ValueError("conditions: a balance study needs at least one of " + ", ".join(CONDITIONS))
        self._robust_consistent()
        self._each_parameter_once()
        return self

    def _robust_consistent(self) -> None:
        """robust_* belong to a wheelie study that uses them: controller "robust" or task robust-tune."""
        uses = self.plant == "wheelie" and ("robust" in self.controllers or self.task == "robust-tune")
        given = [k for k, v in ROBUST_DEFAULTS.items() if getattr(self, k) != v]
        if given and not uses:
            raise ValueError(f"{given[0]}: only a wheelie study with controller \"robust\" or task "
                             "\"robust-tune\" tunes a robust K")
        if self.task == "robust-tune":
            if self.robust_objective is not None:
                raise ValueError("robust_objective: a robust-tune study names its objectives in controllers "
                                 f"({', '.join(ROBUST_TUNE_CONTROLLERS)})")
            if self.limit is not None:
                raise ValueError("limit: a robust-tune study has no limit search")
        if self.robust_box is not None:
            if not self.robust_box:
                raise ValueError("robust_box is empty; give at least one \"user.mass\" = [low, high]")
            for k, (lo, hi) in self.robust_box.items():
                if not lo < hi:
                    raise ValueError(f"robust_box.{k} = [{lo}, {hi}]: low must be below high")

    def _firmware_consistent(self) -> None:
        """The firmware is Freerun's (appendix C): a balance scenario study in that mode."""
        from wheeliekit.sim.firmware import CHAIN_ELEMENTS
        if self.plant != "balance" or self.task != "scenario":
            raise ValueError("firmware: only balance studies with task = \"scenario\" run the firmware")
        if self.modes != ["freerun"]:
            raise ValueError(f"firmware: the appendix-C firmware runs Freerun; modes = {self.modes} must be [\"freerun\"]")
        if self.firmware_law == "printed" and self.controllers != ["pi"]:
            raise ValueError("firmware_law = \"printed\" runs the firmware's own PI: controllers must be [\"pi\"]")
        if self.firmware_law == "design" and (self.discrete is None or any(
                c not in ("pi", "lqr", "robust", "scheduled") for c in self.controllers)):
            raise ValueError("firmware_law = \"design\" runs a sampled linear law (pi, lqr, robust, scheduled) "
                             "with discrete = Ts")
        for name in self.firmware_ideal:
            if name not in CHAIN_ELEMENTS:
                raise ValueError(f"firmware_ideal: {name!r} is not an element of the chain; expected some of "
                                 f"{', '.join(CHAIN_ELEMENTS)}")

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
        names = [a.name for a in self.axes] + list((self.sampling.ranges if self.sampling else {}))
        return names + list(self.base)

    def canonical(self) -> str:
        data = self.model_dump(mode="json")
        for k, v in ROBUST_DEFAULTS.items():  # added later: unset, they leave older studies' hashes alone
            if data.get(k) == v:
                data.pop(k)
        return json.dumps(data, sort_keys=True)

    @property
    def spec_hash(self) -> str:
        return hashlib.sha256(self.canonical().encode()).hexdigest()[:16]


def _error_text(exc: ValidationError, path: Path) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(k) for k in err["loc"])
    value = err.get("input")
    if err["type"] == "extra_forbidden":
        known = ", ".join(StudySpec.model_fields)
        return f"{path}: unknown key {loc!r} (= {value!r}); known keys: {known}"
    if err["type"] == "value_error":
        return f"{path}: {err['ctx']['error'] if 'ctx' in err else err['msg']}"
    where = f"{loc} = {value!r}" if loc else repr(value)
    return f"{path}: {where} is not allowed; {err['msg'].lower()}"


def load_spec(path: str | Path) -> StudySpec:
    """Read and validate a study; errors name the file and line, or the key, value and allowed."""
    path = Path(path)
    data = read_toml(path)
    study = data.pop("study", None)
    if not isinstance(study, dict):
        raise ConfigError(f"{path}: missing [study] table")
    merged = {**study, **data}
    try:
        spec = StudySpec.model_validate(merged)
    except ValidationError as exc:
        raise ConfigError(_error_text(exc, path)) from None
    from wheeliekit.sweeps.points import count_points, validate_names

    points = count_points(spec)
    if points == 0:
        raise ConfigError(f"{path}: the study has no points (an empty list of controllers, modes, "
                          "conditions or axis values)")
    if points > MAX_POINTS:
        raise ConfigError(f"{path}: the study expands to {points:,} points, more than the limit of "
                          f"{MAX_POINTS:,}; split it into several studies")
    validate_names(spec, path)
    return spec
