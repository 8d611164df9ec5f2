"""One certification run, as the CLI and the reports use it: a controller, a box, its common-
Lyapunov certificate and (optionally) its saturation-aware region, for either chair."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from wheeliekit.errors import ConfigError
from wheeliekit.robustness.invariant_ellipsoid import RegionCertificate
from wheeliekit.robustness.lyapunov import Certificate

BALANCE_BOX = {"m4": (60.0, 120.0), "l4": (0.30, 0.40)}  # the users: mass (kg), centre-of-mass height (m)
WHEELIE_GAINS = ("paper", "lqr", "tuned")
CERTIFICATE_COLUMNS = {
    "plant": ("-", "derived, derived-fit (seed 001) or wheelie (seed 000)"),
    "controller": ("-", "control law"), "mode": ("-", "operating mode (seed 001)"),
    "box": ("-", "parameter box certified"), "certified": ("-", "a common P was found and verified"),
    "alpha": ("1/s", "certified decay rate (linearised plant: the chair at upright, phase 2 at balance)"),
    "alpha_censored": ("-", "upper: α reached the search's top (alpha_max), a bound, not a result"),
    "worst_grid_eigenvalue": ("1/s", "slowest sampled mode (linearised)"),
    "grid_in_vertex_hull": ("-", "share of grid systems inside the vertices' hull"),
    "destabilising_point": ("-", "a sampled unstable point, if any"),
    "region_reach_nominal": ("rad", "largest certified initial tilt (θ3 or φ), linearised, nominal chair"),
    "region_reach_box": ("rad", "the same (linearised) for every chair of the box"),
    "region_reach_nonlinear": ("rad", "largest certified initial tilt (θ3 or φ), nonlinear chair / phase 2 "
                               "without rolling resistance, nominal user"),
    "region_censored": ("-", "upper: the nonlinear reach is that of the state box tried, a bound"),
    "region_status": ("-", "why a region is missing: FR, SM, sampled or failed (see the legend)"),
    "input_bound": ("V or N·m", "the saturation the region respects"),
}
MODEL_OF = {  # column → the model its certificate holds for (the legend of the pages)
    "alpha": "linearised: the chair at upright (eq 4.63's form, no rolling resistance) / phase 2 at balance",
    "region_reach_nominal": "linearised, under the input bound (±24 V / |τ| ≤ τ_max), the nominal chair or user",
    "region_reach_box": "linearised, under the input bound, every chair or user of the box",
    "region_reach_nonlinear": "nonlinear chair / phase 2 without rolling resistance, under the input bound "
                              "(convex hull of its Jacobians over a box of states)",
}


@dataclass(frozen=True)
class Certification:
    """A controller's certificate over a parameter box and its regions of attraction (nominal and over the
    box), as the CLI and reports show them."""

    plant: str
    """The model: derived, derived-fit (seed 001) or wheelie (seed 000)."""
    controller: str
    """The law's name (pi, lqr, smc, …; the wheelie's gains: paper, lqr, tuned)."""
    mode: str | None
    """The operating mode (seed 001); None for the wheelie."""
    certificate: Certificate
    """The common-Lyapunov certificate over the box (a DiscreteCertificate for a sampled law)."""
    region_nominal: RegionCertificate | None = None
    """The linearised region of attraction under the input bound, nominal chair or user; None: not asked."""
    region_box: RegionCertificate | None = None
    """The same for every chair or user of the box; None: not asked."""
    region_nonlinear: RegionCertificate | None = None
    """The nonlinear chair (or phase 2) without rolling resistance, nominal user; None: not asked."""
    input_bound: float | None = None
    """The saturation the regions respect: V (balance) or N·m (wheelie)."""
    meta: dict = field(default_factory=dict)
    """Further facts of the run (a sampled law's Ts [s], the wheelie's K), merged into ``to_dict``."""

    def summary(self) -> dict:
        """One row of the certification table (CERTIFICATE_COLUMNS): the certificate's decay rate [1/s]
        and grid, and the regions' reach [rad]."""
        from wheeliekit.robustness.balance_regions import region_code
        c, rn, rb, rl = self.certificate, self.region_nominal, self.region_box, self.region_nonlinear
        return {"plant": self.plant, "controller": self.controller, "mode": self.mode,
                "box": "; ".join(f"{k} {lo:g}–{hi:g}" for k, (lo, hi) in c.box.items()),
                "certified": c.certified, "alpha": c.alpha, "alpha_censored": c.alpha_censored,
                "worst_grid_eigenvalue": c.worst_grid_eigenvalue,
                "grid_in_vertex_hull": c.grid_in_vertex_hull,
                "destabilising_point": str(c.destabilising_point) if c.destabilising_point else "",
                "region_reach_nominal": rn.reach if rn else np.nan,
                "region_reach_box": rb.reach if rb else np.nan,
                "region_reach_nonlinear": rl.reach if rl else np.nan,
                "region_censored": rl.censored if rl else "",
                "region_status": ", ".join(dict.fromkeys(region_code(r.status) for r in (rn, rb, rl)
                                                         if r is not None and not r.certified)),
                "input_bound": self.input_bound}

    def to_dict(self) -> dict:
        """The summary with the certificate and the regions as dicts, their NumPy re-checks and the
        run's meta, for JSON."""
        return {**self.summary(), "certificate": self.certificate.to_dict(),
                "verified_in_numpy": self.certificate.verify(),
                "region_nominal": self.region_nominal.to_dict() if self.region_nominal else None,
                "region_box": self.region_box.to_dict() if self.region_box else None,
                "region_nonlinear": self.region_nonlinear.to_dict() if self.region_nonlinear else None,
                "region_verified_in_numpy": all(r.verify() for r in self._regions() if r.certified),
                **self.meta}

    def _regions(self):
        return [r for r in (self.region_nominal, self.region_box, self.region_nonlinear) if r is not None]


def certify_balance(controller: str, mode: str, plant: str = "derived", box: dict | None = None,
                    points: int = 4, region: bool = True, Ts: float | None = None) -> Certification:
    """Seed 001: certificate of one designed controller over ``box`` (kg, m), and its ±24 V region;
    a sampled law (Ts [s], or the discrete sliding mode) gets the discrete certificate, no region.

    ``controller`` in ``mode``, designed for and run on ``plant`` (derived or derived-fit); ``box``:
    {BalanceParams field: (low, high)}, default BALANCE_BOX; ``points``: grid values per parameter (at
    most 3 for the box's region); ``region``: also the regions of attraction (nominal, box,
    nonlinear). Returns a Certification."""
    from wheeliekit.control.balance_designs import design_balance, plant_params
    from wheeliekit.params.balance import BalanceParams
    from wheeliekit.params.validation import validated
    from wheeliekit.robustness.balance_regions import nonlinear_region, region_of_attraction
    from wheeliekit.robustness.certificates import certify_box

    base = plant_params(plant)
    box = dict(box or BALANCE_BOX)
    for name, (lo, hi) in box.items():  # names and ranges validated before any work
        for v in (lo, hi):
            validated(BalanceParams, {**base.model_dump(), name: v})
    law = design_balance(controller, mode, plant, Ts)
    if getattr(law, "Ts", None):
        from wheeliekit.robustness.balance_regions import SAMPLED
        from wheeliekit.robustness.discrete_lyapunov import certify_box_discrete
        why = RegionCertificate.refused(SAMPLED)
        return Certification(plant, controller, mode, certify_box_discrete(law, base, box, points),
                             *((why, why, why) if region else (None, None, None)), input_bound=24.0,
                             meta={"Ts": law.Ts})
    cert = certify_box(law, base, box, points)
    regions = (region_of_attraction(law, base), region_of_attraction(law, base, box, min(points, 3)),
               nonlinear_region(law, base)) if region else (None, None, None)
    return Certification(plant, controller, mode, cert, *regions, input_bound=24.0)


def certify_wheelie(gains: str = "paper", box: dict | None = None, points: int = 4,
                    torque_max: float = 100.0, region: bool = True) -> Certification:
    """Seed 000: certificate of the wheelie's gains over a box of users, and the torque-bounded region.

    ``gains``: paper, lqr or tuned (WHEELIE_GAINS); ``box``: {dotted parameter: (low, high)} (kg, m),
    default WHEELIE_BOX; ``points``: grid values per parameter; ``torque_max``: the regions' torque
    bound [N·m]; ``region``: also the regions of attraction (nominal, box, nonlinear). Returns a
    Certification."""
    from wheeliekit.models import compose
    from wheeliekit.params import preset
    from wheeliekit.robustness.wheelie_certificates import (WHEELIE_BOX, certify_wheelie_box,
                                                            wheelie_nonlinear_region, wheelie_region)
    from wheeliekit.robustness.wheelie_families import wheelie_controller

    if gains not in WHEELIE_GAINS:
        raise ConfigError(f"--controller {gains!r} is not allowed for the wheelie; expected one of "
                          f"{', '.join(WHEELIE_GAINS)}")
    base = preset()
    box = dict(box or WHEELIE_BOX)
    for name, (lo, hi) in box.items():  # names and ranges validated before any work
        for v in (lo, hi):
            base.replace(**{name: v})  # a one-line ParameterError if invalid
    law = wheelie_controller(gains, compose(base))
    cert = certify_wheelie_box(law, box, base, points)
    regions = (wheelie_region(law, torque_max, None, base), wheelie_region(law, torque_max, box, base),
               wheelie_nonlinear_region(law, torque_max, base)) if region else (None, None, None)
    return Certification("wheelie", gains, None, cert, *regions, input_bound=torque_max,
                         meta={"K": [float(k) for k in law.K]})


def _overview_row(job: tuple) -> dict:
    kind, name, mode, points = job
    run = certify_wheelie(name, points=points) if kind == "wheelie" else \
        certify_balance(name, mode, "derived-fit", points=points)
    return run.summary()


def overview(points: int = 3, workers: int | None = None) -> pd.DataFrame:
    """Every controller of both seeds over its default box: the table of the reports (rows computed
    on ``workers`` processes; default: the machine's cores), with ``points`` grid values per
    parameter; the balance laws on derived-fit. Returns one ``Certification.summary`` row per law."""
    from concurrent.futures import ProcessPoolExecutor

    jobs = [("wheelie", g, None, points) for g in ("paper", "lqr")]
    jobs += [("balance", c, mode, points) for mode in ("freerun", "indoor", "joystick")
             for c in ("pi", "lqr", "smc", "robust", "scheduled")]
    if workers == 1:
        return pd.DataFrame([_overview_row(j) for j in jobs])
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return pd.DataFrame(list(pool.map(_overview_row, jobs)))
