"""First-order propagation of parameter uncertainty to outcomes, and the sampling that checks it.

An outcome y = F(x) of the uncertain parameters x (an Uncertainty) has, to first order,
σ_y² = ∇Fᵀ·Σ·∇F at the nominal x. For closed-form outcomes (the lift-off torque, eq 62; the tipping
angles) ∇F is taken by central differences of the exact function, with a step of STEP_SHARE·σ per
parameter; the solved lift-off NLP has its own sensitivities (ocp.sensitivity). ``sample`` draws x
from N(x̄, Σ) and evaluates F at every draw, for the tests and for users who want the distribution.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from wheeliekit.uncertainty.spec import Uncertainty

STEP_SHARE = 1e-3  # central-difference step as a share of σ (outcomes are smooth in the parameters)


def with_values(params, names, values):
    """A copy of the parameter set ``params`` with the dotted ``names`` set to ``values`` (validated)."""
    return params.replace(**{n: float(v) for n, v in zip(names, values)})


def gradient(outcome: Callable[[object], dict], params, unc: Uncertainty) -> tuple[dict, dict]:
    """(nominal outcome, name → ∇ over unc.names) at ``params``: ``outcome`` maps a parameter set to a dict of
    floats; each derivative is a central difference with step STEP_SHARE·σ (a parameter with σ = 0
    gets derivative 0)."""
    nominal = outcome(params)
    grads = {k: np.zeros(len(unc)) for k in nominal}
    for j, (name, value, sigma) in enumerate(zip(unc.names, unc.nominal, unc.sigma)):
        if sigma == 0.0:
            continue
        h = STEP_SHARE * sigma
        plus = outcome(with_values(params, [name], [value + h]))
        minus = outcome(with_values(params, [name], [value - h]))
        for k in nominal:
            grads[k][j] = (plus[k] - minus[k]) / (2 * h)
    return nominal, grads


def first_order(outcome: Callable[[object], dict], params, unc: Uncertainty) -> dict:
    """name → {value, sd}: each ``outcome`` at the nominal ``params`` and its first-order standard
    deviation √(∇ᵀΣ∇) under ``unc``, in the outcome's unit."""
    nominal, grads = gradient(outcome, params, unc)
    return {k: {"value": float(nominal[k]), "sd": standard_deviation(grads[k], unc)} for k in nominal}


def standard_deviation(grad: np.ndarray, unc: Uncertainty) -> float:
    """√(∇ᵀ·Σ·∇) for the gradient ``grad`` over the names of ``unc``."""
    return float(np.sqrt(max(0.0, grad @ unc.covariance @ grad)))


def draws(unc: Uncertainty, n: int, seed: int = 0) -> np.ndarray:
    """n × len(unc) samples of N(nominal, Σ) (NumPy's generator with ``seed``)."""
    rng = np.random.default_rng(seed)
    return rng.multivariate_normal(unc.nominal, unc.covariance, size=n, method="eigh")


def sample(outcome: Callable[[object], dict], params, unc: Uncertainty, n: int, seed: int = 0):
    """A DataFrame of ``n`` draws of ``unc`` (generator ``seed``) about ``params``: one column per
    uncertain parameter and one per ``outcome``."""
    import pandas as pd

    xs = draws(unc, n, seed)
    rows = [{**dict(zip(unc.names, x)), **outcome(with_values(params, unc.names, x))} for x in xs]
    return pd.DataFrame(rows)
