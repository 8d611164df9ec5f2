"""Write results as files: CSV tables with column dictionaries and their HTML pages."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from wheeliekit.files import replacing
from wheeliekit.reports.tables import write_table

if TYPE_CHECKING:  # each writer imports its page module when it runs: a command loads only its own
    from wheeliekit.models.liftoff_torque import LiftoffTorque, TorqueMap
    from wheeliekit.ocp.liftoff import LiftoffResult
    from wheeliekit.robustness.trunk_fitting import LeanTable
    from wheeliekit.robustness.wheelie_families import FamilyRun
    from wheeliekit.sim.balance import BalanceRun


def prepare_dir(out: str | Path) -> Path:
    """The output folder ``out`` as a Path, created (with its parents) if missing."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return out


def write_liftoff(result: LiftoffResult, out: str | Path, drawing: dict | None = None, params=None, given=None,
                  origin: str = "preset", uncertainty: dict | None = None) -> dict:
    """trajectory.csv (+ column dictionary) and liftoff.html in ``out`` for the lift-off
    ``result``; returns the paths (``trajectory_csv`` or ``last_iterate_csv``, and
    ``html``). A failed solve writes last_iterate.csv instead, and a solution and a last
    iterate never sit side by side: the other name's files from an earlier run in
    ``out`` are removed. ``drawing``: the chair's points
    (models.trunk.compose_trunk(...).points) for the animation; ``params``: the user and
    chair solved for, listed on the page (a user other than the paper's is not compared
    with the paper); ``given``, ``origin``: where the user's values came from (the names given on the
    command line, and "preset" or the params file for the rest; None: inferred from the preset,
    reports.liftoff_pages.user_and_chair); ``uncertainty``: the outcomes' ± (liftoff_page)."""
    from wheeliekit.ocp.liftoff import TRAJECTORY_COLUMNS
    from wheeliekit.reports.liftoff_pages import liftoff_page

    out = prepare_dir(out)
    stem, other = ("trajectory", "last_iterate") if result.success else ("last_iterate", "trajectory")
    for stale in (f"{other}.csv", f"{other}.columns.csv", f"{other}.parquet"):
        (out / stale).unlink(missing_ok=True)
    columns = TRAJECTORY_COLUMNS if result.success else {
        k: (unit, f"{meaning} (last iterate of a failed solve)") for k, (unit, meaning) in TRAJECTORY_COLUMNS.items()}
    csv = write_table(result.trajectory, out / f"{stem}.csv", columns)
    html = liftoff_page(result, drawing=drawing, params=params, given=given, origin=origin,
                        uncertainty=uncertainty).write(out / "liftoff.html")
    return {f"{stem}_csv": str(csv), "html": str(html)}


def write_curb(result, out: str | Path, who: str | None = None, drawing: dict | None = None,
               recovery: dict | None = None, climb: float | None = None, rear=None) -> dict:
    """curb_trajectory.csv (+ column dictionary, ocp.curb.CURB_TRAJECTORY_COLUMNS) in ``out``, or
    curb_last_iterate.csv for a failed solve (the other name's files from an earlier run removed);
    with ``rear`` (sim.rear_climb.RearClimb) the rear wheels' climb as curb_rear_climb.csv
    (CLIMB_FRAME_COLUMNS); with ``who`` (the user, for the title) a solved ascent also gets curb.html
    (reports.curb_pages: the chair ``drawing`` over the curb, the ``recovery``, the rear wheels' ``climb``
    torque [N·m] and their climb). Returns the paths.

    ``result``: the curb solve (its ``success`` and ``trajectory``); the paths are
    returned as text under ``curb_trajectory_csv`` or ``curb_last_iterate_csv``, and ``html``."""
    from wheeliekit.ocp.curb import CURB_TRAJECTORY_COLUMNS

    out = prepare_dir(out)
    stem, other = ("curb_trajectory", "curb_last_iterate") if result.success else ("curb_last_iterate", "curb_trajectory")
    for stale in (f"{other}.csv", f"{other}.columns.csv"):
        (out / stale).unlink(missing_ok=True)
    columns = CURB_TRAJECTORY_COLUMNS if result.success else {
        k: (unit, f"{meaning} (last iterate of a failed solve)") for k, (unit, meaning) in CURB_TRAJECTORY_COLUMNS.items()}
    files = {f"{stem}_csv": str(write_table(result.trajectory, out / f"{stem}.csv", columns))}
    for stale in ("curb.html", "curb_rear_climb.csv", "curb_rear_climb.columns.csv"):
        (out / stale).unlink(missing_ok=True)  # never a page or climb of an earlier solve beside this one's
    if rear is not None and len(rear.frame):
        from wheeliekit.sim.rear_climb import CLIMB_FRAME_COLUMNS
        files["rear_climb_csv"] = str(write_table(rear.frame, out / "curb_rear_climb.csv", CLIMB_FRAME_COLUMNS))
    if who is not None and result.success:
        from wheeliekit.reports.curb_pages import curb_page
        files["html"] = str(curb_page(result, who, drawing, recovery, climb, rear).write(out / "curb.html"))
    return files


def write_torque_map(torque_map: TorqueMap, nominal: LiftoffTorque, out: str | Path,
                     params: dict | None = None, lean: LeanTable | None = None, uncertainty: dict | None = None) -> dict:
    """liftoff_torque_map.csv (+ column dictionary) and liftoff_torque_map.html in ``out``; with
    ``lean`` also trunk_lean.csv (τ_nf with the trunk held leaned) and its section on the page.

    ``torque_map``, ``nominal``, ``params`` and ``uncertainty`` as liftoff_pages.torque_map_page; returns
    the paths as text under ``map_csv``, ``lean_csv`` (with ``lean``) and ``html``."""
    from wheeliekit.models.liftoff_torque import MAP_COLUMNS
    from wheeliekit.reports.liftoff_pages import torque_map_page
    from wheeliekit.robustness.trunk_fitting import LEAN_COLUMNS

    out = prepare_dir(out)
    csv = write_table(torque_map.frame, out / "liftoff_torque_map.csv", MAP_COLUMNS)
    files = {"map_csv": str(csv)}
    if lean is not None:
        files["lean_csv"] = str(write_table(lean.frame, out / "trunk_lean.csv", LEAN_COLUMNS))
    html = torque_map_page(torque_map, nominal, params, lean, uncertainty).write(out / "liftoff_torque_map.html")
    return {**files, "html": str(html)}


def write_family_run(run: FamilyRun, out: str | Path, drawing: dict | None = None,
                     phi0: float | None = None) -> dict:
    """summary.csv, series.csv (each with a column dictionary) and wheelie.html in ``out``;
    ``drawing`` and ``phi0`` (the nominal chair's points and initial angle) animate its nominal case.

    ``run``: the family cases' summary and series; returns the paths as text under
    ``summary_csv``, ``series_csv`` and ``html``."""
    from wheeliekit.reports.wheelie_pages import families_page
    from wheeliekit.robustness.wheelie_families import SUMMARY_COLUMNS
    from wheeliekit.sim.hybrid import SERIES_COLUMNS

    out = prepare_dir(out)
    summary = write_table(run.summary, out / "summary.csv", SUMMARY_COLUMNS)
    series_columns = {**SERIES_COLUMNS, "case": ("-", "case id (summary.csv)"),
                      "family": ("-", "family of the case"), "value": ("-", "family value")}
    series = write_table(run.series, out / "series.csv", series_columns)
    html = families_page(run, drawing=drawing, phi0=phi0).write(out / "wheelie.html")
    return {"summary_csv": str(summary), "series_csv": str(series), "html": str(html)}


def write_balance_run(run: BalanceRun, out: str | Path) -> dict:
    """balance.csv (+ column dictionary) and balance.html in ``out``.

    ``run``: the closed-loop balance run; returns the paths as text under ``series_csv``
    and ``html``."""
    from wheeliekit.reports.balance_pages import balance_run_page
    from wheeliekit.sim.balance import BALANCE_COLUMNS

    out = prepare_dir(out)
    csv = write_table(run.frame, out / "balance.csv", BALANCE_COLUMNS)
    html = balance_run_page(run).write(out / "balance.html")
    return {"series_csv": str(csv), "html": str(html)}


def write_designs(reproduction, linear: dict, out: str | Path) -> dict:
    """designs.csv (+ column dictionary), linearisation CSVs and designs.html in ``out``.

    ``reproduction`` and ``linear`` as balance_pages.designs_page; each plant of
    ``linear`` writes ``linear_<plant>.csv`` and ``poles_<plant>.csv``. Returns the
    paths as text under ``designs_csv`` and ``html``."""
    from wheeliekit.control.balance_reproduction import COLUMNS
    from wheeliekit.reports.balance_pages import designs_page

    out = prepare_dir(out)
    csv = write_table(reproduction, out / "designs.csv", COLUMNS)
    for plant, (entries, poles) in linear.items():
        for table, name in ((entries, f"linear_{plant}.csv"), (poles, f"poles_{plant}.csv")):
            with replacing(out / name) as partial:
                table.to_csv(partial, index=False)
    html = designs_page(reproduction, linear).write(out / "designs.html")
    return {"designs_csv": str(csv), "html": str(html)}
