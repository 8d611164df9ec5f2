"""One accurate phase-2 trajectory of the wheelie model (eqs 34/38), by SciPy's DOP853."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from wheeliekit.models import WheelieBody
from wheeliekit.models.wheelie import PHASE2_STATES, phase2, phase2_energy

TorqueLaw = Callable[[float, np.ndarray], float]
ForceLaw = Callable[[float, np.ndarray], tuple[float, float]]


@dataclass(frozen=True)
class Trajectory:
    """Sampled states, torque and mechanical energy (SI) of one simulation."""

    frame: pd.DataFrame = field(repr=False)
    """The samples: t [s], phi [rad], dphi [rad/s], theta [rad], dtheta [rad/s], tau [N·m], energy [J]."""
    status: str
    """``ok``, or the integrator's message when it failed."""

    def to_frame(self) -> pd.DataFrame:
        """A copy of the samples: t [s], phi [rad], dphi [rad/s], theta [rad], dtheta [rad/s], tau [N·m],
        energy [J]."""
        return self.frame.copy()

    def to_dict(self) -> dict:
        """The status and every column of the samples as a list, for JSON."""
        return {"status": self.status, **self.frame.to_dict(orient="list")}


def simulate_phase2(body: WheelieBody, x0, t_final: float, torque: TorqueLaw | None = None,
                    force: ForceLaw | None = None, samples: int = 501,
                    rtol: float = 1e-10, atol: float = 1e-12) -> Trajectory:
    """Integrate phase 2 from x0 = (φ, φ̇, θ, θ̇) over [0, t_final] s under τ(t, x) and w(t, x).

    ``body``: a composed WheelieBody (eqs 34/38); x0 [rad, rad/s, rad, rad/s]; ``torque``: the law τ(t, x) [N·m]
    (default none); ``force``: the push w(t, x) = (F [N], its height along the upper body [m]) (default none);
    ``samples``: equally spaced output times; ``rtol``, ``atol``: DOP853's tolerances. Returns a Trajectory."""
    f, energy = phase2(), phase2_energy()
    p = body.to_vector()
    torque = torque or (lambda t, x: 0.0)
    force = force or (lambda t, x: (0.0, 0.0))

    def rhs(t, x):
        return np.asarray(f(x, torque(t, x), p, force(t, x))).ravel()

    t_eval = np.linspace(0.0, t_final, samples)
    sol = solve_ivp(rhs, (0.0, t_final), np.asarray(x0, float), method="DOP853", t_eval=t_eval,
                    rtol=rtol, atol=atol)
    x = sol.y
    frame = pd.DataFrame({"t": sol.t, **{c: x[i] for i, c in enumerate(PHASE2_STATES)}})
    frame["tau"] = [torque(t, x[:, k]) for k, t in enumerate(sol.t)]
    frame["energy"] = np.asarray(energy(x, p)).ravel()
    return Trajectory(frame, "ok" if sol.success else sol.message)
