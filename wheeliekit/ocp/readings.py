"""J, τ_nf and the phase-2 coefficients under each plausible reading of seed 000's ambiguities.

The seed does not say consistently whether Mr and JR are one wheel or both, prints an h_cg that
contradicts its x_nf, and never prints the upper body's inertia (docs/explanations/readings.md).
"""

from __future__ import annotations

import pandas as pd

from wheeliekit.models import compose
from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem
from wheeliekit.params.presets import CALIBRATED_JC_SCALE, preset
from wheeliekit.models.liftoff_torque import liftoff_torque_of
from wheeliekit.reference import SEED000_LIFTOFF, SEED000_TABLE1

READINGS = {
    "table1-literal": ("Table 1: both wheels' mass in M and Mr, one JR; Winter Jc "
                       "(preset agile2009-literal)", {}),
    "table1-calibrated": ("as table1-literal with Jc calibrated to J = 964.3 "
                          "(preset agile2009-nominal)", {"reading.jc_scale": CALIBRATED_JC_SCALE}),
    "one-wheel": ("appendix 7.1 'massa de uma roda': Mr and JR of one wheel",
                  {"reading.wheel_mass_count": 1}),
    "both-wheels": ("paper §2.1 text: Mr and JR of both wheels",
                    {"reading.wheel_inertia_count": 2}),
    "hcg-above-ground": ("Table 1 h_cg = 0.436 m read as height above the ground (hip at axle "
                         "height)", {"chair.hip_height": 0.305}),
}

READING_COLUMNS = {
    "reading": ("-", "name of the reading"), "meaning": ("-", "what is assumed"),
    "J": ("N²·s", "minimum effort ∫τ²dt"), "J_rel_published": ("-", "J / 964.3 − 1"),
    "peak_torque": ("N·m", "largest |τ|"), "rise_time": ("s", "first time |φ| ≤ 5 % φ0"),
    "tau_liftoff": ("N·m", "eq 62"), "accel_liftoff": ("m/s²", "eq 42"),
    "Mc": ("kg", "upper body"), "Jc": ("kg·m²", "upper body about its centre of mass"),
    "l": ("m", "axle to upper-body centre of mass"), "phi0": ("rad", "initial angle"),
    "Mr": ("kg", "rear wheel mass in M11"), "JR": ("kg·m²", "rear wheel inertia in M11"),
    "status": ("-", "IPOPT status"),
}


def reading_table(options: LiftoffOptions | None = None) -> pd.DataFrame:
    """One row per reading of READINGS: J [N²·s] and τ_nf [N·m] (eq 62) beside the
    phase-2 coefficients (READING_COLUMNS), each lift-off solved with ``options``
    (LiftoffOptions; default its defaults)."""
    problem = LiftoffProblem(options)
    base = preset("agile2009-literal")
    rows = []
    for name, (meaning, changes) in READINGS.items():
        body = compose(base.replace(**changes))
        result = problem.solve(body)
        lt = liftoff_torque_of(body)
        rows.append({"reading": name, "meaning": meaning, "J": result.J,
                     "J_rel_published": result.J / SEED000_LIFTOFF["J"][0] - 1.0,
                     "peak_torque": result.peak_torque, "rise_time": result.rise_time,
                     "tau_liftoff": lt.tau_liftoff, "accel_liftoff": lt.accel_liftoff,
                     **{k: getattr(body, k) for k in ("Mc", "Jc", "l", "phi0", "Mr", "JR")},
                     "status": result.status})
    return pd.DataFrame(rows, columns=list(READING_COLUMNS))


PUBLISHED_ROW = {"tau_liftoff": SEED000_TABLE1["tau_liftoff"][0],
                 "accel_liftoff": SEED000_TABLE1["accel_liftoff"][0], "J": SEED000_LIFTOFF["J"][0]}
