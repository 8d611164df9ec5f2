"""Turn pydantic's validation errors into one-line ParameterErrors naming field, value and range."""

from __future__ import annotations

import re
from typing import TypeVar, get_args

from pydantic import BaseModel, ValidationError

from wheeliekit.errors import ParameterError

M = TypeVar("M", bound=BaseModel)


def model_of(annotation):
    """The pydantic model an annotation holds: itself, or the model inside ``X | None``, ``list[X]``,
    ``tuple[X, ...]`` (None if there is none)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in get_args(annotation):
        found = model_of(arg)
        if found is not None:
            return found
    return None


def field_info(model: type[BaseModel], loc: tuple):
    """The pydantic FieldInfo at the key path ``loc`` of ``model`` (through optional, list and nested
    models); None when the path leaves the models."""
    info = None
    for key in loc:
        model = model_of(model)
        if model is None:
            return None
        info = model.model_fields.get(key)
        if info is None:
            return None
        model = info.annotation
    return info


def _bounds_of(info) -> dict:
    """The numeric bounds (Ge, Gt, Le, Lt) of a field, also those on a list's items."""
    found = {type(m).__name__: m for m in info.metadata}
    for arg in get_args(info.annotation):  # list[Annotated[float, Field(gt=0)]]
        for m in getattr(arg, "__metadata__", ()):
            for item in getattr(m, "metadata", [m]):
                found.setdefault(type(item).__name__, item)
    return found


def _allowed(info) -> str:
    if info is None:
        return "a valid value"
    bounds = _bounds_of(info)
    lo = bounds.get("Ge") or bounds.get("Gt")
    hi = bounds.get("Le") or bounds.get("Lt")
    unit = (info.json_schema_extra or {}).get("unit", "")
    if not unit:  # "measured periods [s]": the description's closing bracket
        found = re.search(r"\[([^\]\[]+)\]\s*$", info.description or "")
        unit = found.group(1) if found else ""
    unit = f" {unit}" if unit and unit != "-" else ""
    if lo is not None and hi is not None:
        left = "[" if "Ge" in bounds else "("
        right = "]" if "Le" in bounds else ")"
        lo_v = getattr(lo, "ge", getattr(lo, "gt", None))
        hi_v = getattr(hi, "le", getattr(hi, "lt", None))
        return f"a number in {left}{lo_v}, {hi_v}{right}{unit}"
    if lo is not None:
        return f"a number {'>=' if 'Ge' in bounds else '>'} {getattr(lo, 'ge', getattr(lo, 'gt', None))}{unit}"
    if hi is not None:
        return f"a number {'<=' if 'Le' in bounds else '<'} {getattr(hi, 'le', getattr(hi, 'lt', None))}{unit}"
    return (info.description or "a valid value")


def _path(loc: tuple) -> str:
    """A location as the file says it: ``inertia[0].trials[2].periods[1]``."""
    out = ""
    for key in loc:
        out += f"[{key}]" if isinstance(key, int) else (f".{key}" if out else str(key))
    return out


def validated(model: type[M], data: dict, source: str | None = None) -> M:
    """Build ``model`` from ``data``; the first problem becomes a ParameterError naming
    ``source`` (e.g. the file the data came from) when given."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = tuple(k for k in err["loc"] if isinstance(k, str))
        field = _path(err["loc"]) or model.__name__
        if err["type"] == "extra_forbidden":
            parent = model_of(field_info(model, loc[:-1]).annotation if len(loc) > 1 else model)
            names = ", ".join(parent.model_fields) if parent is not None else ""
            owner = ".".join(loc[:-1]) or model.__name__
            raise ParameterError(field, err["input"], f"a key of {owner}: {names}", source,
                                 message=f"{field} is not a parameter; {owner} has: {names}") from None
        if err["type"] == "value_error":
            msg = str(err["ctx"]["error"]) if "ctx" in err else err["msg"]
            raise ParameterError(field, err.get("input"), msg, source, message=msg) from None
        info = field_info(model, loc)
        allowed = _allowed(info)
        if err["type"] == "missing":
            meaning = f" ({info.description})" if info is not None and info.description else ""
            raise ParameterError(field, None, allowed, source,
                                 message=f"{field} is missing{meaning}; expected {allowed}") from None
        if err["type"] == "finite_number":
            allowed = allowed.replace("a number", "a finite number", 1) if "a number" in allowed else "a finite number"
            raise ParameterError(field, err.get("input"), allowed, source) from None
        if err["type"] == "literal_error":
            allowed = err["msg"].replace("Input should be ", "")
        raise ParameterError(field, err.get("input"), allowed, source) from None
