"""Designs recomputed from the thesis's own printed A, B (plant ``thesis-linear``), beside the
printed values (seed 001 eqs 5.16–5.97), and the derived linearisation beside eq 4.63.

Entries are compared matrix by matrix: |ours − printed| ≤ tol · max|printed| over the matrix, because
the printed A, B carry two decimals and small entries cannot be matched relatively.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from wheeliekit import reference_seed001 as printed
from wheeliekit.control.balance_designs import design_balance, linear_plant, plant_params
from wheeliekit.control.design import zoh

MODE_KEYS = {"freerun": "FREERUN", "indoor": "INDOOR", "joystick": "JOYSTICK"}
# where the documentation explains these comparisons (its path in the repository; in the site,
# explanations/seed001.html)
DOCUMENTED = "docs/explanations/seed001.md, \"Designs from the thesis's own A, B\""
# Tolerances (fractions of the matrix's largest printed entry) and why.
TOLERANCES = {
    "A_d": (0.01, "ZOH of the rounded A, B: 4-decimal print"),
    "B_d": (0.03, "ZOH of the rounded A, B: 4-decimal print of small numbers"),
    "lqr_K": (0.06, "Riccati on the 2-decimal A, B; the θ3 column is the most sensitive"),
    "lqr_Ki": (0.01, "the integrator gains are nearly independent of the rounding"),
    "lqr_poles": (0.05, "eigenvalues of the rounded closed loop"),
    "lqr_d_K": (0.05, "discrete Riccati on the rounded model; the ω gains differ most"),
    "lqr_d_Ki": (0.25, "the ω integrator gains differ by up to 20 % (" + DOCUMENTED + ")"),
    "pi_placed": (1e-6, "the placed poles must equal the requested ones"),
    "pi_freerun_K": (0.02, "freerun's placement happens to land on the printed gains"),
    "smc_S": (0.10, "the regular form amplifies the rounding of B's direction (" + DOCUMENTED + ")"),
    "smc_ueq": (0.05, "u_eq = −(SB)⁻¹SA depends little on S"),
}
COLUMNS = {"quantity": ("-", "what is compared"), "where": ("-", "printed in"),
           "mode": ("-", "operating mode"), "entry": ("-", "row, column"),
           "printed": ("-", "printed value"), "ours": ("-", "recomputed"),
           "rel_diff": ("-", "ours/printed − 1"), "tolerance": ("-", "fraction of max|printed|"),
           "within": ("-", "|ours − printed| ≤ tolerance·max|printed|")}


def _rows(quantity, where, mode, ours, ref, tol_key):
    ours, ref = np.atleast_2d(np.asarray(ours, float)), np.atleast_2d(np.asarray(ref, float))
    tol = TOLERANCES[tol_key][0]
    scale = np.max(np.abs(ref))
    rows = []
    for (i, j), p in np.ndenumerate(ref):
        o = ours[i, j]
        rows.append({"quantity": quantity, "where": where, "mode": mode, "entry": f"{i},{j}",
                     "printed": p, "ours": o, "rel_diff": (o / p - 1.0) if p else np.nan,
                     "tolerance": tol, "within": abs(o - p) <= tol * scale + 1e-12})
    return rows


def _sorted_poles(p):
    p = np.asarray(p, complex)
    return p[np.lexsort((p.imag, p.real))]


def thesis_linear_reproduction() -> pd.DataFrame:
    """Every reproduced matrix beside the printed one, entry by entry, with its tolerance."""
    A, B = linear_plant("thesis-linear")
    rows = []
    Ad, Bd = zoh(A, B, 0.02)
    rows += _rows("A_d", printed.A_D_EQ_5_22["where"], "-", Ad, printed.A_D_EQ_5_22["value"], "A_d")
    rows += _rows("B_d", printed.B_D_EQ_5_22["where"], "-", Bd, printed.B_D_EQ_5_22["value"], "B_d")
    for mode, key in MODE_KEYS.items():
        title = key.title()
        lqr = design_balance("lqr", mode, "thesis-linear")
        for name, ours, tol in (("K", lqr.K, "lqr_K"), ("KI", lqr.Ki, "lqr_Ki")):
            ref = getattr(printed, f"LQR_{name}_{key}")
            rows += _rows(f"LQR {name}", ref["where"], mode, ours, ref["value"], tol)
        ref_poles = printed.LQR_CLOSED_LOOP_POLES["value"][title]
        rows += _rows("LQR closed-loop poles (real part)", printed.LQR_CLOSED_LOOP_POLES["where"], mode,
                      _sorted_poles(lqr.poles).real, _sorted_poles(ref_poles).real, "lqr_poles")
        dlqr = design_balance("lqr", mode, "thesis-linear", Ts=0.02)
        for name, ours, tol in (("K", dlqr.K, "lqr_d_K"), ("KI", dlqr.Ki, "lqr_d_Ki")):
            ref = getattr(printed, f"LQR_D_{name}_{key}")
            rows += _rows(f"discrete LQR {name}", ref["where"], mode, ours, ref["value"], tol)
        pi = design_balance("pi", mode, "thesis-linear")
        requested = np.array(printed.PI_DESIRED_POLES["value"][title], float)
        rows += _rows("PI placed poles", printed.PI_DESIRED_POLES["where"], mode,
                      np.sort(pi.poles.real), np.sort(requested), "pi_placed")
        for name, ours in (("K", pi.K), ("KI", pi.Ki)):
            ref = getattr(printed, f"PI_{name}_{key}")
            tol = "pi_freerun_K" if mode == "freerun" else None
            r = _rows(f"PI {name} (not unique)", ref["where"], mode, ours, ref["value"],
                      tol or "pi_freerun_K")
            if tol is None:  # shown, not judged: two inputs leave the placement gain free
                for row in r:
                    row["tolerance"], row["within"] = np.nan, None
            rows += r
        smc = design_balance("smc", mode, "thesis-linear")
        ref_S = _printed_surface(key)
        S = smc.S * (ref_S[0] / smc.S[0])  # a surface is defined up to scale: match the first entry
        rows += _rows("SMC surface (scaled to the printed first entry)", _where_surface(key), mode,
                      S, ref_S, "smc_S")
        ref_ueq, where_ueq = _printed_ueq(key)
        rows += _rows("SMC equivalent control", where_ueq, mode, smc.K_eq, ref_ueq, "smc_ueq")
    return pd.DataFrame(rows, columns=list(COLUMNS))


def _printed_surface(key):
    return {"INDOOR": printed.SMC_INDOOR_S_EQ_5_80, "FREERUN": printed.SMC_FREERUN_S_EQ_5_90,
            "JOYSTICK": printed.SMC_JOYSTICK_S_EQ_5_97}[key]["value"]


def _where_surface(key):
    return {"INDOOR": printed.SMC_INDOOR_S_EQ_5_80, "FREERUN": printed.SMC_FREERUN_S_EQ_5_90,
            "JOYSTICK": printed.SMC_JOYSTICK_S_EQ_5_97}[key]["where"]


def _printed_ueq(key):
    if key == "JOYSTICK":  # only the 2-decimal row of the law (eq 5.96) is printed
        law = printed.SMC_JOYSTICK_LAW_EQ_5_96
        return np.asarray(law["value"]["u_eq"])[0], law["where"]
    ref = printed.SMC_INDOOR_UEQ_EQ_5_82 if key == "INDOOR" else printed.SMC_FREERUN_UEQ_EQ_5_91
    return ref["value"], ref["where"]


def linearisation_beside_printed(plant: str = "derived") -> tuple[pd.DataFrame, pd.DataFrame]:
    """(entries of A, B beside eq 4.63; open-loop poles beside eqs 4.66–4.73) for a derived plant."""
    A, B = linear_plant(plant, plant_params(plant))
    rows = []
    for name, ours, ref in (("A", A, printed.A_EQ_4_63), ("B", B, printed.B_EQ_4_63)):
        for (i, j), p in np.ndenumerate(ref["value"]):
            rows.append({"matrix": name, "entry": f"{i},{j}", "printed": p, "ours": ours[i, j],
                         "rel_diff": (ours[i, j] / p - 1.0) if p else np.nan})
    poles = pd.DataFrame({"printed": np.sort(printed.TF_POLES_EQ_4_66_73["value"]),
                          "ours": np.sort(np.linalg.eigvals(A).real)})
    poles["rel_diff"] = poles["ours"] / poles["printed"] - 1.0
    return pd.DataFrame(rows), poles
