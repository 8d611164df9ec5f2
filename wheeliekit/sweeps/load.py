"""Reading a study file: parse the TOML, validate the spec, count its points and check every value
it sets against its task (``load_spec``); errors name the file and, where known, the line or key."""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from wheeliekit.errors import ConfigError, ParameterError
from wheeliekit.params.toml_io import read_toml
from wheeliekit.params.validation import field_info, model_of
from wheeliekit.sweeps.points import count_points
from wheeliekit.sweeps.registry import task_of
from wheeliekit.sweeps.spec import MAX_POINTS, StudySpec


def _error_text(exc: ValidationError, path: Path) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(k) for k in err["loc"])
    value = err.get("input")
    if err["type"] == "extra_forbidden":
        keys = [k for k in err["loc"] if isinstance(k, str)]
        owner = model_of(field_info(StudySpec, tuple(keys[:-1])).annotation) if len(keys) > 1 else StudySpec
        table = f"[{'.'.join(keys[:-1])}]" if len(keys) > 1 else "[study]"
        known = ", ".join(owner.model_fields) if owner is not None else ""
        return f"{path}: unknown key {loc!r} (= {value!r}); {table} has: {known}"
    if err["type"] == "value_error":
        return f"{path}: {err['ctx']['error'] if 'ctx' in err else err['msg']}"
    where = f"{loc} = {value!r}" if loc else repr(value)
    return f"{path}: {where} is not allowed; {err['msg'].lower()}"


def load_spec(path: str | Path) -> StudySpec:
    """Read and validate the study in TOML file ``path``; returns the StudySpec. Raises ConfigError
    naming the file and the line, or the key, value and what is allowed."""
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
    points = count_points(spec)
    if points == 0:
        raise ConfigError(f"{path}: the study has no points (an empty list of controllers, modes, "
                          "conditions or axis values)")
    if points > MAX_POINTS:
        raise ConfigError(f"{path}: the study expands to {points:,} points, more than the limit of "
                          f"{MAX_POINTS:,}; split it into several studies")
    validate_names(spec, path)
    return spec


def validate_names(spec: StudySpec, path: Path | str = "spec") -> None:
    """Check that every swept or fixed parameter or input of ``spec`` exists and each value (and
    range end, and limit search end) is allowed for its task, and that every metric asked for is one
    the task records; raises ConfigError naming ``path`` (the study file)."""
    task = task_of(spec)
    base = task.base_params(spec)
    candidates = {name: [value] for name, value in spec.base.items()}
    for axis in spec.axes:
        candidates.setdefault(axis.name, []).extend(axis.points())
    for name, (lo, hi) in (spec.sampling.ranges.items() if spec.sampling else []):
        candidates.setdefault(name, []).extend([lo, hi])
    for name, values in candidates.items():
        for value in values:
            try:
                task.with_values(spec, base, {name: value})
            except ParameterError as exc:
                raise ConfigError(f"{path}: {exc}") from None
    try:
        task.check_values(spec, base)
    except ParameterError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    if spec.limit is not None:
        for value in (spec.limit.low, spec.limit.high):
            try:
                task.with_values(spec, base, {spec.limit.name: value})
            except ParameterError as exc:
                raise ConfigError(f"{path}: limit: {exc}") from None
    known = task.metric_names(spec)
    for m in spec.metrics:
        if m not in known:
            raise ConfigError(f"{path}: metrics: {m!r} is not recorded by {spec.plant}/{spec.task}; "
                              f"expected some of {', '.join(known)}")
