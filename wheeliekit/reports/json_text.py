"""Strict JSON text of results: NumPy scalars as numbers, NaN and Inf as null (no other imports,
so that a command printing JSON loads nothing of the page machinery)."""

from __future__ import annotations

import json
import math


def json_default(value):
    """json.dumps default for NumPy scalars: ``value.item()`` for anything with an
    ``item`` method; TypeError for any other ``value``."""
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def dumps(obj) -> str:
    """JSON text of ``obj`` with NaN/Inf as null (strict JSON).

    Dicts, lists and tuples are cleaned item by item (tuples become lists) and NumPy
    scalars become Python numbers first."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if hasattr(v, "item") and not isinstance(v, (str, bytes)):
            return clean(v.item())
        return v
    return json.dumps(clean(obj), default=json_default)
