"""Dotted parameter names (``user.offset``, ``chair.frame_inertia``, ``m4``): their numeric values."""

from __future__ import annotations

from wheeliekit.errors import ParameterError


def numeric_value(params, name: str) -> float:
    """The value of the dotted parameter ``name`` in the parameter set ``params`` (WheelieParams, BalanceParams);
    ``user.mass`` without a given mass is the BMI's mass (User.body_mass) [kg]. An unknown name, or
    one that is not a number, is a ParameterError naming the known keys."""
    if name == "user.mass" and getattr(params, "user", None) is not None and params.user.mass is None:
        return float(params.user.body_mass)
    node = params
    for key in name.split("."):
        fields = getattr(type(node), "model_fields", None)
        if fields is None or key not in fields:
            known = ", ".join(fields) if fields else ""
            raise ParameterError(name, None, "", message=f"{name} is not a parameter; known here: {known}")
        node = getattr(node, key)
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise ParameterError(name, node, "", message=f"{name} is not a number and cannot be estimated or carry "
                                                     "an uncertainty")
    return float(node)


def allowed_range(params, name: str) -> tuple[float, float]:
    """(low, high) the dotted parameter ``name`` of ``params`` may take, from its field's bounds (−inf/inf where
    the field has none); strict bounds are returned as the bound itself."""
    node, info = params, None
    for key in name.split("."):
        fields = getattr(type(node), "model_fields", None)
        if fields is None or key not in fields:
            numeric_value(params, name)  # raises the error naming the known keys
        info = fields[key]
        node = getattr(node, key)
    low, high = -float("inf"), float("inf")
    for m in info.metadata:
        for attr in ("ge", "gt"):
            if getattr(m, attr, None) is not None:
                low = float(getattr(m, attr))
        for attr in ("le", "lt"):
            if getattr(m, attr, None) is not None:
                high = float(getattr(m, attr))
    return low, high
