"""A simulator of the wheelie on its rear wheels written for the tests from eqs 34/38 (seed 000), not
the package's: the trials the estimator is checked on are made by code it does not share."""

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from wheeliekit.models import compose

K = np.array([-340.0, -105.0, -7.0])  # a state-feedback law on (φ, φ̇, θ̇), τ = −K·x, applied continuously


def simulate(params, torque, x0, duration, rate, seed=0):
    """Eqs 34/38 on the rear wheels, level ground, no resistance: M(φ)·(θ̈, φ̈) = (τ + Mc·R·l·φ̇²·sin φ,
    −τ + Mc·g·l·sin φ), M = [[J_R + (Mr + Mc)·R², Mc·R·l·cos φ], [Mc·R·l·cos φ, Jc + Mc·l²]], from ``x0``
    = (φ, φ̇, θ, θ̇) with the torque ``torque(t, x)`` evaluated at every instant (DOP853, rtol 1e-11);
    logged every 1/rate s with small sensor noise, the torque as applied at the sample."""
    b = compose(params)

    def rhs(t, x):
        phi, dphi, _, dtheta = x
        tau = torque(t, x)
        m11, m12, m22 = b.JR + (b.Mr + b.Mc) * b.R ** 2, b.Mc * b.R * b.l * np.cos(phi), b.Jc + b.Mc * b.l ** 2
        f = np.array([tau + b.Mc * b.R * b.l * dphi ** 2 * np.sin(phi), -tau + b.Mc * b.g * b.l * np.sin(phi)])
        ddtheta, ddphi = np.linalg.solve([[m11, m12], [m12, m22]], f)
        return [dphi, ddphi, dtheta, ddtheta]

    t = np.arange(0.0, duration + 1e-9, 1.0 / rate)
    sol = solve_ivp(rhs, (0, duration), x0, t_eval=t, rtol=1e-11, atol=1e-12, method="DOP853")
    rng = np.random.default_rng(seed)
    x = sol.y
    tau = np.array([torque(tk, xk) for tk, xk in zip(t, x.T)])
    return pd.DataFrame({"t": t, "phi": x[0] + rng.normal(0, 1e-3, t.size),
                         "dphi": x[1] + rng.normal(0, 5e-3, t.size), "theta": x[2] + rng.normal(0, 2e-3, t.size),
                         "tau": tau})


def continuous_trial(params, duration=5.0, rate=100.0, seed=0):
    """A wheelie balanced from φ = 0.05 rad by τ = −K·(φ, φ̇, θ̇) + a 3 Hz sine of 8 N·m, applied
    continuously, logged at ``rate`` Hz."""
    def torque(t, x):
        return float(-K @ np.array([x[0], x[1], x[3]]) + 8.0 * np.sin(2 * np.pi * 3.0 * t))

    return simulate(params, torque, [0.05, 0.0, 0.0, 0.0], duration, rate, seed)


def liftoff_trial(params, duration=3.0, rate=40.0, seed=0):
    """A lift-off: from rest at the casters' lift-off angle φ0 (the composition's), τ = −K·(φ, φ̇, θ̇)
    applied continuously pulls the chair up to balance (τ peaks at 115 N·m, φ overshoots to
    −0.064 rad), logged at ``rate`` Hz."""
    def torque(t, x):
        return float(-K @ np.array([x[0], x[1], x[3]]))

    return simulate(params, torque, [compose(params).phi0, 0.0, 0.0, 0.0], duration, rate, seed)
