"""Readings of the stability criterion behind seed 001's Tables 6.1–6.4, and the cells each one
brings within tolerance.

The dissertation (J. M. Serafin, *Modelagem, análise e controle de um protótipo de cadeira de rodas
auto-equilibrista*, UFSC 2019; §6.1) tables the value "at the limit of the system's stability"
without saying what stable means, how long it simulated or whether the ±24 V saturation was
allowed. Each reading here is one answer its text
supports or leaves open (``Reading.passage``): a horizon, a settling band, a fall angle, the
saturation level or whether saturating at all counts as unstable, the chair's inertias as
fitted or geometric, the gains designed on the printed A, B. ``measure`` runs the shipped table
studies (the thesis's controllers PI, LQR, sliding mode; no certificates) under each reading and
judges every printed cell by the reproduction's tolerance; ``python -m
wheeliekit.reports.table_readings --out FILE`` writes the data file the reproduction reads
(``wheeliekit/data/seed001_table_readings.json``): per reading the cells it brings within, per
cell that differs under the shipped criterion every reading's value and the explanation.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

DATA_FILE = Path(__file__).resolve().parent.parent / "data" / "seed001_table_readings.json"
COMMAND = "python -m wheeliekit.reports.table_readings --out wheeliekit/data/seed001_table_readings.json"
TABLES = ("61", "62", "63", "64")
THESIS_CONTROLLERS = ("pi", "lqr", "smc")  # the thesis's PI, LQR and MD


@dataclass(frozen=True)
class Reading:
    """One reading of the limit's definition: ``criterion`` (fields of ``sweeps.spec.LimitCriterion``,
    in their units), the simulated plant ``model`` and the ``design_plant`` of the gains (study
    fields; None: the table study's own), what it ``changes`` and the ``passage`` of the thesis that
    supports it or leaves it open."""

    changes: str
    passage: str
    criterion: dict = field(default_factory=dict)
    model: str | None = None
    design_plant: str | None = None


READINGS = {
    "shipped": Reading("none: 10 s, |θ̇3| < 0.05 rad/s at the end, fall past 0.5 rad, ±24 V, 90 % lock",
                       "§6.1 tables the values 'no limite de estabilidade' without defining it"),
    "horizon-5s": Reading("each run lasts 5 s", "§6.1 gives no horizon; ch. 6's scenarios run 10–20 s",
                          {"t_final": 5.0}),
    "horizon-20s": Reading("each run lasts 20 s", "as horizon-5s", {"t_final": 20.0}),
    "horizon-30s": Reading("each run lasts 30 s", "as horizon-5s", {"t_final": 30.0}),
    "band-0.01": Reading("settled: |θ̇3| < 0.01 rad/s at the end", "§6.1: no settling band stated",
                         {"final_rate": 0.01}),
    "band-0.2": Reading("settled: |θ̇3| < 0.2 rad/s at the end", "as band-0.01", {"final_rate": 0.2}),
    "upright-0.01": Reading("settled upright: also |θ3| < 0.01 rad at the end",
                            "§6.1 'estabilidade' read as returning to the equilibrium",
                            {"final_theta3": 0.01}),
    "no-fall-only": Reading("stable = finite and no fall; no settling or lock test",
                            "§6.1 read literally: the limit is where the chair is lost",
                            {"final_rate": 1e9, "saturation_lock": 2.0}),
    "no-lock": Reading("saturating through the last second allowed", "§7 (24 V with anti wind-up) "
                       "allows saturation; nothing says a saturated end fails", {"saturation_lock": 2.0}),
    "fall-0.3rad": Reading("fall past 0.3 rad (17°)", "no fall angle is stated", {"fall": 0.3}),
    "fall-1.0rad": Reading("fall past 1.0 rad (57°)", "as fall-0.3rad", {"fall": 1.0}),
    "sat-19.2V": Reading("the motors saturate at 19.2 V", "§6.1: 'não ultrapasse 80 % ... 19,2 V'",
                         {"u_max": 19.2}),
    "unsaturated": Reading("no voltage saturation", "the model of ch. 4 has none; §6.1 only asks "
                           "saturation be avoided", {"u_max": 1e4}),
    "never-24V": Reading("unstable once |u| reaches 24 V", "§6.1: saturation 'é a principal causa "
                         "de instabilidade'; PI holds more 'sem atingir a saturação'; ch. 7 "
                         "conclusions: instability 'somente em decorrência da saturação'",
                         {"peak_voltage": 24.0}),
    "never-19.2V": Reading("unstable once |u| reaches 19.2 V", "§6.1's 80 % rule", {"peak_voltage": 19.2}),
    "geometric": Reading("the chair's inertias geometric (model derived), not fitted to eq 4.63",
                         "the thesis prints no inertias (24 unknown, Table 4.1 masses and lengths only)",
                         model="derived", design_plant="derived"),
    "printed-design": Reading("gains designed on the printed A, B (eq 4.63), run on the fitted chair",
                              "ch. 5 designs every controller on eq 4.63", design_plant="thesis-linear"),
}


def cell_key(table: str, controller: str, quantity: str, mode: str, condition) -> str:
    """The reproduction row's quantity for the cell of ``table`` ("6.1"–"6.4"), ``controller``,
    ``quantity``, ``mode`` and ``condition``: "Table 6.4 pi l3 [freerun-2]"."""
    return f"Table {table} {controller} {quantity} [{mode}-{condition}]"


def cell_kind(table: str, controller: str, quantity: str, mode: str, condition) -> str:
    """The printed kind of the cell of ``table``, ``controller``, ``quantity``, ``mode`` and
    ``condition`` (as cell_key): ``lower-bound`` for '+2000', else ``value``."""
    from wheeliekit import reference_seed001 as printed
    if table != "6.4":
        return "value"
    kinds = printed.TABLE_6_4_ROBUSTNESS.get("kind", {})
    return kinds.get({"pi": "PI", "lqr": "LQR", "smc": "MD"}.get(controller, ""), {}).get(quantity, {}).get(
        f"{str(mode).title()}-{condition}", "value")


def cell_within(table: str, kind: str, published: float, limit: float, censored: str) -> bool:
    """Whether ``limit`` meets the ``published`` cell of ``table`` (of printed ``kind``) as the
    reproduction judges it: within
    ``verdicts.OPERATING_LIMIT`` (Tables 6.1–6.3, rad) or ``ROBUSTNESS_LIMIT`` (6.4, kg or m);
    censored at the search's top (``censored`` = "upper") only against a printed lower bound it
    passes; censored at the bottom never."""
    from wheeliekit.reports import verdicts
    tol = verdicts.ROBUSTNESS_LIMIT if table == "6.4" else verdicts.OPERATING_LIMIT
    if censored == "upper":
        return kind == "lower-bound" and limit >= published
    if censored == "lower":
        return False
    return tol.holds(published, limit, kind)


def reading_spec(number: str, reading: Reading):
    """The shipped study ``table{number}`` under ``reading``: the thesis's controllers only, no
    certificates, the reading's [criterion], model and design plant."""
    from wheeliekit.sweeps.shipped import load_shipped
    from wheeliekit.sweeps.spec import StudySpec
    data = load_shipped(f"table{number}").model_dump()
    data.update(controllers=list(THESIS_CONTROLLERS), certify=False,
                criterion=reading.criterion or None, name=f"{data['name']}-reading")
    if reading.model:
        data["model"] = reading.model
    if reading.design_plant:
        data["design_plant"] = reading.design_plant
    return StudySpec.model_validate(data)


def measure_reading(reading: Reading, workers: int | None = 1, numbers=TABLES) -> dict:
    """Every printed cell of the tables ``numbers`` under ``reading``: {cell_key: {published, kind,
    limit, censored, reason, within}} (limits in rad, kg or m), from the table studies run in a
    temporary folder on ``workers`` processes."""
    import pandas as pd

    from wheeliekit.sweeps import run_study
    from wheeliekit.sweeps.results import results_frame
    cells = {}
    with tempfile.TemporaryDirectory() as tmp:
        for number in numbers:
            folder = Path(tmp) / f"table{number}"
            run_study(reading_spec(number, reading), folder, workers=workers)
            frame, _ = results_frame(folder)
            table = f"{number[0]}.{number[1]}"
            for _, r in frame.iterrows():
                if pd.isna(r.get("printed")):
                    continue
                censored = r["limit_censored"] if isinstance(r["limit_censored"], str) else ""
                kind = cell_kind(table, r["controller"], r["quantity"], r["mode"], r["condition"])
                cells[cell_key(table, r["controller"], r["quantity"], r["mode"], r["condition"])] = {
                    "published": float(r["printed"]), "kind": kind, "limit": float(r["limit"]),
                    "censored": censored, "reason": str(r["reason_above"]),
                    "within": cell_within(table, kind, float(r["printed"]), float(r["limit"]), censored)}
    return cells


def value_text(cell: dict, unit: str) -> str:
    """A measured limit (``cell``: limit, censored) in ``unit`` as the explanations show it:
    "0.136 rad", "≥ 2500 kg" (censored at the top), "≤ 80 kg" (at the bottom)."""
    mark = {"upper": "≥ ", "lower": "≤ "}.get(cell["censored"], "")
    return f"{mark}{cell['limit']:.3g} {unit}"


def explanation(values: dict, unit: str, lost: dict, within_total: int) -> str:
    """One line for a differing cell from every reading's measured value (``values``: reading →
    {limit, censored, within}, "shipped" first; limits in ``unit``): the readings that bring it within, each with its
    value and how many of the ``within_total`` cells within under the shipped criterion it moves out
    (``lost``: reading → count); the readings that leave it as shipped; what each other gives."""
    shipped = values["shipped"]
    others = {n: c for n, c in values.items() if n != "shipped"}
    same = [n for n, c in others.items() if c["censored"] == shipped["censored"]
            and math.isclose(c["limit"], shipped["limit"], rel_tol=1e-9, abs_tol=1e-12)]
    hits = [n for n, c in others.items() if c["within"]]
    moved = [n for n in others if n not in same and n not in hits]
    parts = []
    if hits:
        clean = all(lost[n] == 0 for n in hits)
        parts.append(("within under " if clean else "within only under readings that move other cells out: ")
                     + ", ".join(f"{n} {value_text(others[n], unit)} ({lost[n]} of {within_total} out)"
                                 for n in hits))
    else:
        parts.append(f"no reading tried brings it within (shipped {value_text(shipped, unit)})")
    if same:
        parts.append(f"as shipped ({value_text(shipped, unit)}) under " + ", ".join(same))
    if moved:
        parts.append("others: " + ", ".join(f"{n} {value_text(others[n], unit)}" for n in moved))
    return "; ".join(parts)


def explained_otherwise(table: str, key: str, cell: dict) -> bool:
    """Whether the reproduction explains the ``cell`` of ``table`` (its row quantity ``key``)
    without the readings (``reports.reproduce._table_row``):
    Table 6.4 Indoor-1 unstable at nominal, or stable at the search's top below the print's tolerance."""
    from wheeliekit.reports import verdicts
    if cell["censored"] == "lower":
        return table == "6.4" and "[indoor-1]" in key
    if cell["censored"] == "upper":
        tol = verdicts.ROBUSTNESS_LIMIT if table == "6.4" else verdicts.OPERATING_LIMIT
        return cell["limit"] <= cell["published"] * (1 + (tol.rel or 0)) + (tol.abs or 0)
    return False


def measure(names=None, workers: int | None = 1, progress=print) -> dict:
    """The data file's content: per reading (``names``, default all of READINGS) its definition and
    the differing cells it brings within; per cell that differs under ``shipped`` (the reproduction's
    criterion) every reading's value and the explanation; the table studies run on ``workers``
    processes; ``progress`` called with each reading's name as it starts."""
    names = list(names or READINGS)
    if "shipped" not in names:
        names.insert(0, "shipped")
    runs = {}
    for name in names:
        progress(name)
        runs[name] = measure_reading(READINGS[name], workers)
    base = runs["shipped"]
    differing = [k for k, c in base.items() if not c["within"] and not explained_otherwise(k.split()[1], k, c)]
    within = [k for k in base if base[k]["within"]]
    lost = {n: sum(not runs[n][k]["within"] for k in within) for n in names}
    readings = {}
    for name in names:
        r = READINGS[name]
        readings[name] = {"changes": r.changes, "passage": r.passage, "criterion": r.criterion,
                          "model": r.model, "design_plant": r.design_plant,
                          "within_of_differing": sum(runs[name][k]["within"] for k in differing),
                          "lost_of_within": lost[name]}
    cells = {}
    for key in differing:
        unit = "rad" if key.split()[1] != "6.4" else ("kg" if "mass" in key else "m")
        values = {n: {f: runs[n][key][f] for f in ("limit", "censored", "reason", "within")} for n in names}
        cells[key] = {"published": base[key]["published"], "kind": base[key]["kind"], "unit": unit,
                      "values": values, "explanation": explanation(values, unit, lost, len(within))}
    return {"command": COMMAND, "cells_judged": len(base), "within": len(within), "differing": len(differing),
            "readings": readings, "cells": cells}


@lru_cache(maxsize=1)
def stored() -> dict:
    """The data file (DATA_FILE) as written by ``measure``; {} when it is absent."""
    return json.loads(DATA_FILE.read_text()) if DATA_FILE.exists() else {}


def stored_explanation(key: str) -> str:
    """The stored explanation of the differing cell whose row quantity is ``key`` (``cell_key``),
    "" when the data file has none."""
    return stored().get("cells", {}).get(key, {}).get("explanation", "")


def main(argv=None) -> None:
    """Measure every reading (one process) and write the data file to ``--out``; ``argv``: the
    command line's arguments (None: the process's)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DATA_FILE)
    ap.add_argument("--readings", nargs="*", default=None, help="names of READINGS (default all)")
    args = ap.parse_args(argv)
    data = measure(args.readings, workers=1, progress=lambda n: print(f"reading {n}", flush=True))
    args.out.write_text(json.dumps(data, indent=1, ensure_ascii=False, allow_nan=False) + "\n")
    print(f"{data['differing']} differing cells; written {args.out}")


if __name__ == "__main__":
    main()
