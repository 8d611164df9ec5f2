"""``wheeliekit reproduce``: every published result of both seeds the toolkit covers, recomputed,
beside the published value, as DIR/reproduction.csv and DIR/index.html (with the other pages)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from wheeliekit import reference_seed001 as printed001
from wheeliekit.reference import PUBLISHED_KIND, SEED000_LIFTOFF, SEED000_TABLE1, SEED000_TORQUE_PER_5CM
from wheeliekit.reports import verdicts
from wheeliekit.reports.html import report_folder
from wheeliekit.reports.reproduction_index import index_page, ordered, row as _judged_row, table_order
from wheeliekit.reports.stages import StageClock
from wheeliekit.reports.tables import write_table

REPRODUCTION_COLUMNS = {
    "quantity": ("-", "what is compared"), "seed": ("-", "000 (wheelie) or 001 (self-balancing)"),
    "where": ("-", "where the seed prints it"), "published": ("see unit", "printed value, in the row's unit"),
    "published_kind": ("-", "value | lower-bound (printed '+2000': more than) | upper-bound ('less than a "
                            "second') | approximate ('about 90') | derived (a ratio of printed values)"),
    "reproduced": ("see unit", "computed by wheeliekit, in the row's unit"),
    "unit": ("-", "unit of published and reproduced"),
    "rel_diff": ("-", "reproduced / published − 1 (a fraction)"),
    "tolerance": ("-", "the tolerance the tests use for the row (reports.verdicts.TOLERANCES)"),
    "verdict": ("-", "within (the tolerance holds, judged by kind: a lower bound is met by any value above "
                     "it) | explained (outside it or not comparable, for the reason in explanation) | differs"),
    "explanation": ("-", "why an explained row is not within its tolerance"),
    "interpretation": ("-", "the preset or plant used, then the reading; 'calibrated' when that preset or "
                            "plant is calibrated (agile2009-nominal: Jc ×1.2706; derived-fit: fitted inertias)"),
}
# What each preset (seed 000) or plant (seed 001) a row is computed on is; whether it is calibrated
# is decided by calibrated(), never written here.
PLANT_DESCRIPTIONS = {
    "agile2009-nominal": "Jc ×{jc_scale:g}",
    "agile2009-literal": "Jc as composed, the Winter posture inertia",
    "thesis-linear": "the printed A, B",
    "derived": "geometric inertias",
    "derived-fit": "three inertias fitted to eq 4.63",
}
CALIBRATED_BALANCE_PLANTS = ("derived-fit",)  # balance_designs.FITTED_INERTIAS


@lru_cache(maxsize=None)
def _jc_scale(plant: str) -> float | None:
    """The Jc scale [-] of a shipped preset, None for a name that is not one (a balance plant)."""
    from wheeliekit.params import preset, preset_names

    return preset(plant).reading.jc_scale if plant in preset_names() else None


def calibrated(plant: str) -> bool:
    """Whether a preset (seed 000) or balance plant (seed 001) carries a calibrated value: a preset
    whose Jc scale is not 1, or a plant with fitted inertias."""
    scale = _jc_scale(plant)
    if scale is not None:
        return scale != 1.0
    if plant not in PLANT_DESCRIPTIONS:
        raise KeyError(f"unknown preset or plant {plant!r}")
    return plant in CALIBRATED_BALANCE_PLANTS


def interpretation(plant: str, detail: str = "") -> str:
    """The ``interpretation`` cell of a row computed on ``plant``: the plant, 'calibrated' or 'no
    calibration' by calibrated(), what the plant is, then ``detail`` (the reading)."""
    described = PLANT_DESCRIPTIONS[plant]
    scale = _jc_scale(plant)
    if scale is not None:
        described = described.format(jc_scale=scale)
    head = f"{plant} ({'calibrated' if calibrated(plant) else 'no calibration'}: {described})"
    return f"{head}; {detail}" if detail else head


# where the documentation explains the "001 designs" rows (its path in the repository; in the site,
# explanations/seed001.html)
_DESIGNS_DOC = "docs/explanations/seed001.md, \"Designs from the thesis's own A, B\""

EXPLANATIONS = {
    "000 lift-off": "J is reproduced with the one calibrated value (Jc ×1.2706, "
                    "docs/explanations/readings.md); the literal reconstruction gives 856.1 N²·s. The rise is the "
                    "first time |φ| ≤ 5 % φ0; the paper only says 'less than a second'.",
    "000 Table 1": "h_cg = 0.436 m is the appendix-6.1 height evaluated with the axle at hip level; "
                   "the 0.5356 m hip height of appendix 6.2 gives the printed x_nf and τ_nf.",
    "000 closed loop": "The tuned gains depend on the settling restrictions the paper chose by trial "
                       "and error (ours: from 4 s, |φ| ≤ 0.01 rad, |φ̇| ≤ 0.02, |θ̇| ≤ 0.1).",
    "001 designs": "Recomputed from the printed two-decimal A, B; PI gains are not unique with two "
                   "inputs (the placed poles are exact); the Indoor sliding surface is ill-conditioned "
                   "in the regular form (" + _DESIGNS_DOC + ").",
    "001 poles": "Derived model with three inertias fitted to eq 4.63 (calibrated); the printed poles "
                 "are not even the eigenvalues of the printed A (those are −23.19, −16.20, −0.90, +7.78).",
    "001 tables": "Limits by bisection with our explicit stability criterion (the thesis states none); "
                  "Table 6.4 Indoor-1 is unstable at nominal for LQR/SMC, as the thesis's own Table 6.2 "
                  "implies (lean limit 0.22 rad < 15°). Every other cell outside its tolerance states the "
                  "readings of the criterion tried on it (horizon, settling band, fall angle, saturation, "
                  "inertias) and what each gives (python -m wheeliekit.reports.table_readings).",
}


def _row(category, quantity, seed, where, published, reproduced, unit, plant, detail="", **judged):
    """A row computed on ``plant`` (a preset or balance plant name; its interpretation() opens the
    row's interpretation, followed by ``detail``), judged by the tolerance of ``quantity`` in
    reports.verdicts.TOLERANCES (seed 000) or the ``tol`` given, and the published kind of
    reference.PUBLISHED_KIND unless ``kind`` is given."""
    judged.setdefault("kind", PUBLISHED_KIND.get(quantity, "value"))
    judged.setdefault("tol", verdicts.TOLERANCES.get(quantity))
    return _judged_row(category, quantity, seed, where, published, reproduced, unit,
                       interpretation(plant, detail), **judged)


def _table_row(number: str, r, quantities, plant: str = "derived-fit") -> dict:
    """A Table 6.x cell computed on ``plant`` (the study's model): censored limits are bounds
    (≥ top / ≤ bottom of the search), never values. A cell outside its tolerance with no other
    explanation takes the one stored for it by ``reports.table_readings`` (the criterion's
    readings tried on it, data/seed001_table_readings.json), if any."""
    from wheeliekit import reference_seed001 as printed
    from wheeliekit.robustness.balance_limits import censored_text
    from wheeliekit.reports.table_readings import cell_key, stored_explanation

    censored = r.get("limit_censored") if isinstance(r.get("limit_censored"), str) else ""
    table = f"{number[0]}.{number[1]}"
    unit = "rad" if number != "64" else ("kg" if "mass" in r["quantity"] else "m")
    kind = "value"
    if number == "64":
        kinds = printed.TABLE_6_4_ROBUSTNESS.get("kind", {})
        kind = kinds.get({"pi": "PI", "lqr": "LQR", "smc": "MD"}.get(r["controller"], ""), {}).get(
            r["quantity"], {}).get(f"{str(r['mode']).title()}-{r['condition']}", "value")
    tol = verdicts.ROBUSTNESS_LIMIT if number == "64" else verdicts.OPERATING_LIMIT
    pub = float(r["printed"])
    ours = np.nan if censored or pd.isna(r["limit"]) else float(r["limit"])
    detail = "bisection, our criterion"
    explanation, within = "", None
    if censored:
        bound = float(r["limit"])
        detail += f"; censored: {censored_text(bound, censored)}"
        if censored == "upper":  # ours ≥ bound
            if kind == "lower-bound" and bound >= pub:
                within = True
            elif bound <= pub * (1 + (tol.rel or 0)) + (tol.abs or 0):
                explanation = (f"our search stops at {bound:.4g} {unit} (the parameter's allowed range) and is "
                               f"still stable there; the thesis prints {'more than ' if kind == 'lower-bound' else ''}"
                               f"{pub:g} {unit}: not comparable beyond the bound")
        elif number == "64" and r["mode"] == "indoor" and str(r["condition"]) == "1":
            explanation = ("unstable at nominal (15° lean), as the thesis's own Table 6.2 implies "
                           "(its Indoor lean limit is below 15°)")
    key = cell_key(table, r["controller"], r["quantity"], r["mode"], r["condition"])
    if not explanation and within is None and not tol.holds(pub, ours, kind):
        explanation = stored_explanation(key)  # the readings of the criterion tried on the cell (data)
    return _row("001 tables", key,
                "001", f"Table {table}", pub, ours, unit, plant, detail, kind=kind, tol=tol,
                explanation=explanation, within=within,
                order=table_order(table, r["controller"], r["quantity"], r["mode"], r["condition"], quantities))


ROBUST_STUDIES = [  # the beyond-the-paper page's tables and the shipped studies behind them
    {"table": "per user", "came_from": "robust_tune over the box's 8 corners, run here",
     "shipped_study": "wheelie_robust_tuning", "full_run": "wheeliekit sweep run wheelie_robust_tuning --out DIR",
     "in_full": "the box ×0.25, ×0.5, ×1, ×1.5, mean and worst effort, 8 corner users each: K, efforts, "
                "regret (its ×1 mean point is this page's K)"},
    {"table": "success", "came_from": "success_rates, 2000 users per region (box, ×1.5, ×2), seed 0, run here",
     "shipped_study": "wheelie_robust_population",
     "full_run": "wheeliekit sweep run wheelie_robust_population --out DIR",
     "in_full": "10,000 users of the box ×2 (the box and ×1.5 are subsets) with the robust K over 27 users"},
    {"table": "sensor", "came_from": "the shipped study wheelie_sensor_offset run here with robust_scenarios = 8 "
                                     "(this page's K), folder robust/wheelie_sensor_offset",
     "shipped_study": "wheelie_sensor_offset", "full_run": "wheeliekit sweep run wheelie_sensor_offset --out DIR",
     "in_full": "the same 108 runs with the robust K over 27 users"},
]


def _sensor_offset_study(folder: Path) -> dict:
    """The shipped study wheelie_sensor_offset with its robust K over the box's 8 corners (the
    beyond-the-paper page's K), as sensor_error_study's dict: runs in its order, tolerated offsets."""
    import inspect

    from wheeliekit.reports.sweep_pages import export_study
    from wheeliekit.robustness.sensor_error import OFFSETS, offset_runs, tolerated_offsets
    from wheeliekit.sweeps import run_study
    from wheeliekit.sweeps.results import results_frame
    from wheeliekit.sweeps.tasks.wheelie_simulate import SENSOR_METRICS
    from wheeliekit.sweeps.shipped import load_shipped

    spec = load_shipped("wheelie_sensor_offset").model_copy(update={"robust_scenarios": 8})
    run_study(spec, folder, workers=1, resume=(folder / "study.sqlite").exists())  # 108 cheap runs: no pool
    export_study(folder)
    frame, _ = results_frame(folder)
    runs = frame.rename(columns={"controller": "law", "phi_sensor_offset": "offset"})
    runs = runs.assign(_law=runs["law"].map({c: i for i, c in enumerate(spec.controllers)}),
                       _offset=runs["offset"].map({d: i for i, d in enumerate(OFFSETS)}))
    runs = runs.sort_values(["_law", "_offset", "gain_scale"])[["law", "offset", "gain_scale", *SENSOR_METRICS]]
    tolerated, first = tolerated_offsets(runs.reset_index(drop=True))
    return {"runs": runs.to_dict(orient="records"), "tolerated_offset": tolerated, "first_failure": first,
            "speed_max": inspect.signature(offset_runs).parameters["speed_max"].default,
            "study": "wheelie_sensor_offset"}


def reproduce(out: str | Path, progress: Callable[[str], None] | None = None, workers: int | None = None) -> dict:
    """Recompute everything into ``out``; returns the written files. Every page shares one copy of
    its scripts in ``out/assets``.

    ``progress`` is called with each stage's message as it starts (None: silent);
    ``workers`` runs the Table 6.x studies and the certificates (None: their default).
    Returns ``index`` and ``reproduction_csv`` (paths), ``rows`` (the table's length),
    ``pages`` (every page's path), and ``stage_s`` and ``stage_cpu_s`` ({stage: wall
    seconds}, {stage: CPU seconds})."""
    Path(out).mkdir(parents=True, exist_ok=True)
    with report_folder(out):
        return _reproduce(out, progress, workers)


def _reproduce(out, progress, workers) -> dict:
    from wheeliekit.control.balance_reproduction import linearisation_beside_printed, thesis_linear_reproduction
    from wheeliekit.control.wheelie import PAPER_K, paper_gains
    from wheeliekit.models import compose
    from wheeliekit.ocp import solve_liftoff
    from wheeliekit.ocp.gain_tuning import tune_gains
    from wheeliekit.params import preset
    from wheeliekit.reports.fitting_pages import write_fitting
    from wheeliekit.reports.sweep_pages import export_study
    from wheeliekit.reports.writers import write_designs, write_family_run, write_liftoff, write_torque_map
    from wheeliekit.robustness.fitting import fitting_table
    from wheeliekit.models.liftoff_torque import liftoff_torque, liftoff_torque_map
    from wheeliekit.robustness.wheelie_families import family_cases, run_cases
    from wheeliekit.sim import rise_scenario, seed000_scenario, simulate_wheelie
    from wheeliekit.sweeps import run_study
    from wheeliekit.sweeps.shipped import load_shipped

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = StageClock(progress)  # each message starts a stage; say.finish() gives their wall times
    rows, pages = [], []
    nominal = preset("agile2009-nominal")

    say("seed 000: lift-off torque and its map")
    lt = liftoff_torque(nominal)
    for key, (pub, unit, where) in SEED000_TABLE1.items():
        ours = lt.h_cg_hip_level if key == "h_cg" else getattr(lt, key)
        rows.append(_row("000 Table 1", key, "000", where, pub, ours, unit, nominal.name,
                         ("h_cg with the axle at hip level; " if key == "h_cg" else "") +
                         "Jc does not enter this quantity"))
    tmap = liftoff_torque_map(nominal)
    pub, unit, where = SEED000_TORQUE_PER_5CM
    rows.append(_row("000 Table 1", "tau_liftoff per +5 cm offset", "000", where, pub,
                     tmap.torque_per_offset(0.05), unit, nominal.name,
                     "least-squares slope over the map, BMI 25; Jc does not enter τ_nf"))
    flat = {f"{k}": v for k, v in nominal.describe().set_index("name")["value"].items()}
    write_torque_map(tmap, lt, out / "liftoff-torque", flat)
    pages.append(("Lift-off torque map (Fig. 35)", "liftoff-torque/liftoff_torque_map.html"))

    say("seed 000: minimum-effort lift-off")
    lift = solve_liftoff(nominal)
    literal_params = preset("agile2009-literal")
    literal = solve_liftoff(literal_params)
    for key, (pub, unit, where) in SEED000_LIFTOFF.items():
        rows.append(_row("000 lift-off", key, "000", where, pub, getattr(lift, key), unit, nominal.name))
    rows.append(_row("000 lift-off", "J (literal reconstruction)", "000", SEED000_LIFTOFF["J"][2],
                     SEED000_LIFTOFF["J"][0], literal.J, "N²·s", literal_params.name,
                     tol=None, explanation="the uncalibrated reconstruction (Winter Jc = 11.85 kg·m²); "
                     "calibrating Jc is what the calibrated row reproduces (docs/explanations/readings.md)"))
    from wheeliekit.models.trunk import compose_trunk
    write_liftoff(lift, out / "liftoff", drawing=compose_trunk(nominal).points, params=nominal)
    pages.append(("Minimum-effort lift-off (Fig. 4)", "liftoff/liftoff.html"))

    say("seed 000: closed loop, tuning and families")
    body = compose(nominal)
    tuned = tune_gains(body)
    paper_J = simulate_wheelie(body, paper_gains(), rise_scenario()).effort(0.0, 5.0)
    rows.append(_row("000 closed loop", "closed-loop J with the paper's K", "000", "paper §5.3", 1000.2,
                     paper_J, "N²·s", nominal.name, "hybrid simulation of the rise"))
    rows.append(_row("000 closed loop", "tuned J / open-loop J", "000", "paper §5.3 (1000.2 / 964.3)",
                     1000.2 / 964.3, tuned.J / tuned.J_open, "-", nominal.name, "our settling restrictions"))
    for i, k in enumerate(PAPER_K):
        rows.append(_row("000 closed loop", f"tuned K{i + 1}", "000", "paper §3.2", float(k), float(tuned.K[i]),
                         "N·m per unit", nominal.name, "our settling restrictions"))
    fam = run_cases(family_cases(nominal, "all"), paper_gains(), seed000_scenario(), engine="batch")
    write_family_run(fam, out / "wheelie", drawing=compose_trunk(nominal).points, phi0=body.phi0)
    pages.append(("Closed loop, families (Figs. 5–7)", "wheelie/wheelie.html"))

    say("seed 001: designs from the printed A, B")
    designs = thesis_linear_reproduction()
    for _, r in designs.iterrows():
        judged = pd.notna(r["tolerance"]) and r["within"] is not None
        rows.append(_row("001 designs", f"{r['quantity']} [{r['mode']}] ({r['entry']})", "001", r["where"],
                         float(r["printed"]), float(r["ours"]), "-", "thesis-linear",
                         tol=verdicts.design_tolerance(float(r["tolerance"])) if judged else None,
                         within=bool(r["within"]) if judged else False,
                         explanation="" if judged else "two inputs leave the PI placement gain free: the "
                         "placed poles are judged instead (" + _DESIGNS_DOC + ")"))
    linear = {p: linearisation_beside_printed(p) for p in ("derived", "derived-fit")}
    for _, r in linear["derived-fit"][1].iterrows():
        rows.append(_row("001 poles", "open-loop pole", "001", printed001.TF_POLES_EQ_4_66_73["where"],
                         float(r["printed"]), float(r["ours"]), "1/s", "derived-fit", tol=verdicts.POLES,
                         explanation="the printed poles are not the eigenvalues of the printed A (those are "
                         "−23.19, −16.20, −0.90, +7.78)"))
    write_designs(designs, linear, out / "designs")
    pages.append(("Seed 001 designs beside the thesis", "designs/designs.html"))

    for number in ("61", "62", "63", "64"):
        say(f"seed 001: Table {number[0]}.{number[1]} (sweep)")
        folder = out / "tables" / f"table{number}"
        spec = load_shipped(f"table{number}")
        run_study(spec, folder, workers=workers, resume=(folder / "study.sqlite").exists())
        export_study(folder)
        frame = pd.read_csv(folder / "results.csv")
        quantities = list(dict.fromkeys(frame["quantity"]))
        for _, r in frame.iterrows():
            if pd.notna(r.get("printed")):
                rows.append(_table_row(number, r, quantities, plant=spec.model))
        pages.append((f"Table {number[0]}.{number[1]}", f"tables/table{number}/results.html"))

    say("certificates of every controller (LMIs)")
    from wheeliekit.reports.certificate_pages import write_overview
    from wheeliekit.robustness.certification import overview
    write_overview(overview(workers=workers), out / "certificates")
    pages.append(("Certificates: common Lyapunov functions and regions of attraction",
                  "certificates/certificates.html"))

    say("fitting table for the nominal user")
    fit = fitting_table(nominal, [(1.75, 75.0)], torque_max=60.0, margin=0.05, curbs=False,
                       ramps=True)  # seed-000's table, with the steepest ramps held
    write_fitting(fit, out / "fitting")
    pages.append(("Fitting: rear-axle offsets for 75 kg, 1.75 m, 60 N·m", "fitting/fitting.html"))

    say("beyond the paper: one K for a box of users, the φ-sensor claim")
    from wheeliekit.ocp.robust_tuning import robust_tune
    from wheeliekit.reports.robust_pages import write_robust_tuning
    from wheeliekit.robustness.population import success_rates
    from wheeliekit.robustness.wheelie_certificates import WHEELIE_BOX
    robust = robust_tune(WHEELIE_BOX, 8, "mean", base=nominal)  # docs/how-to/robust-gains.md's 27: `wheeliekit tune --users`
    gains = {"paper": PAPER_K, "tuned": tuned.K, "robust": robust.K}
    population = success_rates(gains, WHEELIE_BOX, 2000, (1.0, 1.5, 2.0), base=nominal).to_dict()
    sensor = _sensor_offset_study(out / "robust" / "wheelie_sensor_offset")  # the shipped study, S = 8
    write_robust_tuning(robust, out / "robust", population, sensor, ROBUST_STUDIES)
    pages.append(("Beyond the paper: one K for a box of users, its success rates, the φ-sensor claim "
                  "(studies wheelie_robust_tuning, wheelie_robust_population, wheelie_sensor_offset)",
                  "robust/robust_tuning.html"))
    pages.append(("Beyond the paper: study wheelie_sensor_offset (robust K over the box's 8 corners)",
                  "robust/wheelie_sensor_offset/results.html"))

    say("writing the reproduction table and the index")
    table = ordered(rows)
    csv = write_table(table.drop(columns="category"), out / "reproduction.csv", REPRODUCTION_COLUMNS)
    index = index_page(table, pages, EXPLANATIONS)
    index.write(out / "index.html")
    return {"index": str(out / "index.html"), "reproduction_csv": str(csv), "rows": len(table),
            "pages": [str(out / href) for _, href in pages] + [str(out / "index.html")],
            "stage_s": say.finish(), "stage_cpu_s": say.stage_cpu_s}
