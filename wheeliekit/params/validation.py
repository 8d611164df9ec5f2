"""Turn pydantic's validation errors into one-line ParameterErrors naming field, value and range."""

from __future__ import annotations

from typing import TypeVar

from pydantic import BaseModel, ValidationError

from wheeliekit.errors import ParameterError

M = TypeVar("M", bound=BaseModel)


def _field_info(model: type[BaseModel], loc: tuple):
    info = None
    for key in loc:
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            return None
        info = model.model_fields.get(key)
        if info is None:
            return None
        model = info.annotation
    return info


def _allowed(info) -> str:
    if info is None:
        return "a valid value"
    bounds = {type(m).__name__: m for m in info.metadata}
    lo = bounds.get("Ge") or bounds.get("Gt")
    hi = bounds.get("Le") or bounds.get("Lt")
    unit = (info.json_schema_extra or {}).get("unit", "")
    unit = f" {unit}" if unit and unit != "-" else ""
    if lo is not None and hi is not None:
        left = "[" if "Ge" in bounds else "("
        right = "]" if "Le" in bounds else ")"
        lo_v = getattr(lo, "ge", getattr(lo, "gt", None))
        hi_v = getattr(hi, "le", getattr(hi, "lt", None))
        return f"a number in {left}{lo_v}, {hi_v}{right}{unit}"
    if lo is not None:
        return f"a number {'>=' if 'Ge' in bounds else '>'} {getattr(lo, 'ge', getattr(lo, 'gt', None))}{unit}"
    return (info.description or "a valid value")


def validated(model: type[M], data: dict, source: str | None = None) -> M:
    """Build ``model`` from ``data``; the first problem becomes a ParameterError naming
    ``source`` (e.g. the file the data came from) when given."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = tuple(k for k in err["loc"] if isinstance(k, str))
        field = ".".join(loc) or model.__name__
        if err["type"] == "extra_forbidden":
            parent = _field_info(model, loc[:-1]).annotation if len(loc) > 1 else model
            names = ", ".join(parent.model_fields) if hasattr(parent, "model_fields") else ""
            owner = ".".join(loc[:-1]) or model.__name__
            raise ParameterError(field, err["input"], f"a key of {owner}: {names}", source,
                                 message=f"{field} is not a parameter; {owner} has: {names}") from None
        if err["type"] == "value_error":
            msg = str(err["ctx"]["error"]) if "ctx" in err else err["msg"]
            raise ParameterError(field, err.get("input"), msg, source, message=msg) from None
        info = _field_info(model, loc)
        allowed = _allowed(info)
        if err["type"] == "literal_error":
            allowed = err["msg"].replace("Input should be ", "")
        raise ParameterError(field, err.get("input"), allowed, source) from None
