"""The casters' place on the rigid frame: pure geometry, shared by the curb ascent (``ocp.curb``) and the
forward-tipping phase (``models.forward_tip``).

Chair frame: x along the ground from the rear axle's start, y normal to it. The rear axle is at
(R·θ, R) with four wheels down; the caster axle is (L, r_c − R) from it (L the wheelbase, r_c the
caster radius). Pitching the frame nose up by a = φ0 − φ turns that offset by a, counter-clockwise.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def caster_position(phi, theta, phi0, R, L, r_c):
    """The caster axle's position (x, y) [m] for frame angle ``phi`` φ [rad] and wheel
    angle ``theta`` θ [rad]: x from the rear axle's start, y above the lower ground; the
    chair frame pitched nose up by a = φ0 − φ from ``phi0`` φ0 [rad], rear wheel radius
    ``R`` [m], wheelbase ``L`` [m] and caster radius ``r_c`` [m]:

        x = R·θ + L·cos a − (r_c − R)·sin a,   y = R + L·sin a + (r_c − R)·cos a.

    Works on floats, NumPy arrays and CasADi expressions."""
    lib = ca if isinstance(phi, (ca.SX, ca.MX)) or isinstance(theta, (ca.SX, ca.MX)) else np
    a = phi0 - phi
    x = R * theta + L * lib.cos(a) - (r_c - R) * lib.sin(a)
    y = R + L * lib.sin(a) + (r_c - R) * lib.cos(a)
    return x, y
