"""The models a trial identifies, each the one CasADi model of its study: the wheelie's rear-wheel
phase (seed 000 eqs 34/38, input the wheel torque τ) and the balancing chair (seed 001 eq 4.61,
inputs the motor voltages).

Each maps a parameter set to the model's parameter vector p. The wheelie's p comes from the
composition of user and chair (eqs 60–61), which is numeric: the estimator uses p(θ) linearised at
the current estimate, ∂p/∂θ by central differences, and re-linearises until the estimate stops
moving — at the end the linearisation is exact to first order at the estimate. The balancing chair's
p is its parameters themselves (∂p/∂θ exact).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np

from wheeliekit.identify.log import Channel
from wheeliekit.params.dotted import allowed_range, numeric_value


@dataclass(frozen=True)
class TrialModel:
    """A model for identification: its ``name``, state names (the log's channels in state order),
    input names, the log's channels (name → Channel), input alternatives (a motor current for a
    torque), ẋ = ``rhs``(x, u, p) (CasADi), p = ``vector``(params), ``replace``(params, name,
    value) → params, the largest RK4 ``substep`` [s] its dynamics need, and whether IPOPT is given
    the Gauss–Newton Hessian (``gauss_newton``; else CasADi's exact one)."""

    name: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    channels: dict[str, Channel]
    alternatives: dict[str, str]
    rhs: Callable
    vector: Callable
    replace: Callable
    substep: float = 0.0025
    gauss_newton: bool = True
    readings: dict = field(default_factory=dict)
    """Log channels that read a state plus an offset of the parameters: channel → (state, index in p
    of the offset), the logged value being the state minus that entry (the wheelie's IMU ``pitch`` =
    φ − φ0: an offset that moves with the parameters being estimated is estimated with them)."""
    companions: dict = field(default_factory=dict)
    """Readings that need one of some other channels beside them: reading → (channel, …) and why (the
    pitch needs the wheel: without its motion, the rolling resistance at an unseen wheel speed can
    hold the frame at any rest angle, and the offset behind φ0 is confidently wrong)."""
    scaled: dict = field(default_factory=dict)
    """Log channels that are a state times a factor the user gives: channel → (state, option), the
    state = factor × value (the wheel encoder's ``counts`` with --counts-per-rev)."""

    def measured(self, channel: str) -> str:
        """The state a log channel measures (itself, or the state a reading or a scaled channel reads)."""
        return self.readings[channel][0] if channel in self.readings else channel

    def value(self, params, name: str) -> float:
        """The value of the dotted parameter ``name`` (an unknown name is a ParameterError)."""
        return numeric_value(params, name)

    def jacobian(self, params, names, values) -> tuple[np.ndarray, np.ndarray]:
        """(p, ∂p/∂θ) at θ = ``values`` of ``names``: central differences, step 1e-6·max(|θ|, 1e-3)
        (one-sided next to a bound of the parameter's range)."""
        ranges = [allowed_range(params, n) for n in names]
        values = [min(max(v, lo + 1e-9 * max(1.0, abs(lo))), hi - 1e-9 * max(1.0, abs(hi)))
                  for v, (lo, hi) in zip(values, ranges)]  # IPOPT may step a hair past a bound
        at = self.replace(params, names, values)
        p = np.asarray(self.vector(at), float)
        D = np.zeros((p.size, len(names)))
        for j, v in enumerate(values):
            h = 1e-6 * max(abs(v), 1e-3)
            low, high = ranges[j]
            up, down = list(values), list(values)
            up[j] = v + h if v + h < high else v
            down[j] = v - h if v - h > low else v
            D[:, j] = (np.asarray(self.vector(self.replace(params, names, up)))
                       - np.asarray(self.vector(self.replace(params, names, down)))) / (up[j] - down[j])
        return p, D


def _replace(params, names, values):
    if not names:
        return params
    changes = {n: float(v) for n, v in zip(names, values)}
    if hasattr(params, "replace"):  # WheelieParams: dotted names
        return params.replace(**changes)
    from wheeliekit.params.validation import validated

    return validated(type(params), {**params.model_dump(), **changes})


def wheelie_model() -> TrialModel:
    """The wheelie on its rear wheels (phase 2): x = (φ, φ̇, θ, θ̇) [rad, rad/s], u = τ [N·m]; besides
    the states a log may give the IMU's ``pitch`` [rad] (the frame's tilt from its attitude on four
    wheels on level ground, positive in φ's sense: φ = φ0 + pitch, φ0 the rest angle of eq 61's
    composition) and the wheel encoder's ``counts`` (θ = 2π·counts/--counts-per-rev)."""
    from wheeliekit.models import compose
    from wheeliekit.models.wheelie import phase2

    f = phase2()
    n_body = f.numel_in(2)

    def rhs(x, u, p):
        return f(x, u, p[:n_body], ca.DM.zeros(2))

    def vector(params):  # the model's p, then φ0 [rad] (the IMU pitch's offset)
        body = compose(params)
        return [*body.to_vector(), body.phi0]

    channels = {"phi": Channel("rad", math.pi / 2), "dphi": Channel("rad/s", 30.0),
                "theta": Channel("rad", 1e5), "dtheta": Channel("rad/s", 300.0),
                "pitch": Channel("rad", math.pi / 2), "counts": Channel("count", 1e9),
                "tau": Channel("N·m", 2000.0), "current": Channel("A", 2000.0)}
    return TrialModel("wheelie", ("phi", "dphi", "theta", "dtheta"), ("tau",), channels, {"tau": "current"},
                      rhs, vector, _replace, readings={"pitch": ("phi", n_body)},
                      companions={"pitch": (("theta", "dtheta"), "without the wheel's motion the rolling "
                                            "resistance at an unseen wheel speed can hold the frame at any rest "
                                            "angle, so the offset behind φ0 cannot be told (log theta, counts or dtheta)")},
                      scaled={"counts": ("theta", "--counts-per-rev")})


def balance_model() -> TrialModel:
    """The balancing chair (eq 4.61, no inductance): x = (v, ω, θ̇3, θ3) [m/s, rad/s, rad/s, rad],
    u = (V1, V2) [V], no user lean nor disturbance."""
    from wheeliekit.models.balance import W_NAMES, plant, to_vector

    f = plant(False)
    w0 = ca.DM.zeros(len(W_NAMES))

    def rhs(x, u, p):
        return f(x, u, p, w0)

    channels = {"v": Channel("m/s", 20.0), "omega": Channel("rad/s", 20.0), "dtheta3": Channel("rad/s", 30.0),
                "theta3": Channel("rad", math.pi / 2), "V1": Channel("V", 100.0), "V2": Channel("V", 100.0)}
    # one RK4 step per 10 ms sample is enough for its dynamics; the Gauss–Newton Hessian stalls on
    # its multipliers (thousands of iterations), the exact one converges in tens
    return TrialModel("balance", ("v", "omega", "dtheta3", "theta3"), ("V1", "V2"), channels, {}, rhs, to_vector,
                      _replace, substep=0.01, gauss_newton=False)


MODELS = {"wheelie": wheelie_model, "balance": balance_model}
