"""`sweep run`, `sweep status`, `sweep export` (durable, resumable studies; an interrupted run prints
how to resume) and `studies` (the shipped ones)."""

from __future__ import annotations

import contextlib
import functools
import re
import shlex
import signal
import sqlite3
import sys
import threading
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from wheeliekit.cli.common import (JSON, TYPER, _kv_table, _out_dir, _plain, _print_json, _safe, app, err_console,
                                   out_console)
from wheeliekit.errors import ConfigError

sweep_app = typer.Typer(**TYPER, help="Durable, resumable parameter sweeps.")
app.add_typer(sweep_app, name="sweep")


SCHEDULER_ADDRESS = re.compile(r"^(tcp|tls|ws|wss|ucx)://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9._-]+):(\d{1,5})$")


def _check_scheduler(address: str) -> None:
    """A Dask scheduler address is SCHEME://HOST:PORT (scheme tcp, tls, ws, wss or ucx)."""
    match = SCHEDULER_ADDRESS.match(address)
    if not match or not 1 <= int(match.group(3)) <= 65535:
        raise ConfigError(f"--scheduler {address!r} is not allowed; expected tcp://HOST:PORT "
                          "(port 1–65535), e.g. tcp://127.0.0.1:8786")


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C's KeyboardInterrupt, so a run stops the same way."""


def _terminate(signum, frame) -> None:
    raise _Terminated()


def _resume_line(exc: KeyboardInterrupt, spec_file: str, out: Path, workers: int | None,
                 scheduler: str | None, as_json: bool) -> str:
    """The one line an interrupted `sweep run` prints: the signal, the points the store keeps and
    the command (this invocation's, quoted for a POSIX shell, with --resume) that runs the rest."""
    from wheeliekit.sweeps.store import Store

    args = ["wheeliekit", "sweep", "run", spec_file, "--out", str(out)]
    args += ["--workers", str(workers)] if workers is not None else []
    args += ["--scheduler", scheduler] if scheduler else []
    args += ["--json"] if as_json else []
    command = " ".join(shlex.quote(a) for a in [*args, "--resume"])
    kept = "no point is stored yet"
    if Store.exists(out):
        try:
            store = Store(out)
            try:
                counts = store.counts()
            finally:
                store.close()
            kept = f"{counts['done'] + counts['failed']} of {counts['total']} points are kept in {out}"
        except sqlite3.Error:  # the store cannot be read now: its points are still there
            kept = f"the finished points are kept in {out}"
    name = "SIGTERM" if isinstance(exc, _Terminated) else "SIGINT"
    return _plain(f"wheeliekit: interrupted ({name}): {kept}; resume with: {command}")


def _resumable(command):
    """`sweep run` stopped by Ctrl-C (SIGINT) or SIGTERM: what finished stays committed, one line
    on stderr says how many points are kept and how to resume; exit code 130 (SIGINT) or 143."""
    @functools.wraps(command)
    def run(**kwargs):
        main_thread = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None
        try:
            return command(**kwargs)
        except KeyboardInterrupt as exc:
            from wheeliekit.sweeps.executors import settle_pools

            settle_pools()  # the discarded pools' threads end before the exit hooks run
            sys.stderr.write(_resume_line(exc, kwargs["spec_file"], kwargs["out"], kwargs["workers"],
                                          kwargs["scheduler"], kwargs["as_json"]) + "\n")
            raise typer.Exit(143 if isinstance(exc, _Terminated) else 130) from None
        finally:
            if main_thread:
                signal.signal(signal.SIGTERM, previous)
    return run


@contextlib.contextmanager
def _sweep_bar(*columns):
    """A progress bar on stderr that an interrupt removes: the interrupt's one line replaces it; off a
    terminal, where a bar shows nothing, its ``lines`` (progress_lines.LineProgress) are the progress
    (``lines`` is None on a terminal)."""
    from rich.progress import Progress

    if not err_console.is_terminal:
        from wheeliekit.progress_lines import LineProgress

        with Progress(*columns, console=err_console, disable=True) as bar, LineProgress("sweep run") as lines:
            bar.lines = lines
            yield bar
        return
    with Progress(*columns, console=err_console) as bar:
        bar.lines = None
        try:
            yield bar
        except KeyboardInterrupt:
            bar.live.transient = True
            bar.live.stop()
            bar.disable = True  # Progress.stop would end a non-terminal's output with an empty line
            raise


@sweep_app.command("run")
@_resumable
def sweep_run(
    spec_file: str = typer.Argument(..., help="a study file (TOML) or a shipped study's name "
                                              "(see `wheeliekit studies`)"),
    out: Path = typer.Option(..., "--out", help="study folder (holds study.sqlite and exports)"),
    workers: Optional[int] = typer.Option(None, "--workers", help="local processes (default: all cores)"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Dask scheduler, tcp://HOST:PORT"),
    resume: bool = typer.Option(False, "--resume", help="run only the points the folder lacks"),
    as_json: bool = JSON,
):
    """Run a study; every finished point is committed; exports are written at the end. Ctrl-C or
    SIGTERM keeps what finished and prints the command that resumes."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn

    from wheeliekit.reports.sweep_pages import export_study
    from wheeliekit.sweeps import run_study
    from wheeliekit.sweeps.runner import check_folder
    from wheeliekit.sweeps.shipped import resolve_spec

    if workers is not None and scheduler:
        raise ConfigError("give --workers or --scheduler, not both")
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers = {workers} is not allowed; expected an integer ≥ 1")
    if scheduler:
        _check_scheduler(scheduler)
    spec = resolve_spec(spec_file)
    _out_dir(out)
    check_folder(spec, out, resume)  # a refused folder: its one line, and no progress bar before it
    columns = [TextColumn("{task.description}", markup=False), BarColumn(), MofNCompleteColumn(),
               TextColumn("failed {task.fields[failed]}"), TextColumn("{task.fields[rate]:.1f} pt/s"),
               TimeRemainingColumn()]
    with _sweep_bar(*columns) as bar:
        task = bar.add_task(_plain(spec.name), total=None, failed=0, rate=0.0)
        started = {}

        def progress(done, failed, total):
            import time as _t
            now = _t.perf_counter()
            started.setdefault("t", (now, done + failed))
            t0, n0 = started["t"]
            rate = (done + failed - n0) / (now - t0) if now > t0 else 0.0
            if bar.lines is not None:
                bar.lines.update("points", done + failed, total or 0, f"failed {failed}, {rate:.1f} pt/s")
            else:
                bar.update(task, completed=done + failed, total=total, failed=failed, rate=rate)

        summary = run_study(spec, out, workers, scheduler, resume, progress, spec_file=spec_file)
    files = export_study(out)
    payload = {**summary.to_dict(), "outputs": files}
    if as_json:
        _print_json(payload)
        return
    shown = {k: v for k, v in payload.items() if k != "stages"}  # the time split: in --json
    out_console.print(_kv_table(f"Study {spec.name}", shown | {"outputs": ", ".join(files.values())}))


@app.command()
def studies(
    show: Optional[str] = typer.Option(None, "--show", help="print one shipped study's TOML "
                                       "(a template: wheeliekit studies --show quick > mine.toml)"),
    as_json: bool = JSON,
):
    """The studies shipped with wheeliekit: name, description, number of points."""
    from wheeliekit.sweeps.shipped import STUDY_COLUMNS, controller_notes, describe_shipped, load_shipped, shipped_text

    if show is not None:
        text = shipped_text(show)
        sys.stdout.write(text + ("" if text.endswith("\n") else "\n") + "\n" + controller_notes(load_shipped(show)))
        return
    rows = describe_shipped()
    if as_json:
        _print_json({"studies": rows, "columns": {k: {"unit": u, "meaning": m} for k, (u, m) in STUDY_COLUMNS.items()}})
        return
    table = Table(title="Shipped studies (wheeliekit sweep run NAME --out DIR)")
    for column in ("name", "points", "task", "description"):
        table.add_column(column, justify="right" if column == "points" else "left")
    for r in rows:
        table.add_row(_safe(r["name"]), str(r["points"]), _safe(f"{r['plant']}/{r['task']}"), _safe(r["description"]))
    out_console.print(table)


@sweep_app.command("status")
def sweep_status(out: Path = typer.Argument(..., help="study folder"), as_json: bool = JSON):
    """Points done, failed and missing in a study folder, and whether a coordinator runs it now."""
    from wheeliekit.sweeps import study_status

    status = study_status(out)
    if as_json:
        _print_json(status)
        return
    running = status.pop("running")
    status["running"] = (f"yes: host {running['host']}, pid {running['pid']}, since {running['since']}"
                         if running else "no")
    out_console.print(_kv_table(f"Study {status['name']}", status))


@sweep_app.command("export")
def sweep_export(out: Path = typer.Argument(..., help="study folder"),
                 map_metric: Optional[str] = typer.Option(
                     None, "--map", help="the metric the heat map and summary.csv show (default: the "
                     "study's [report] map, else the first metric that varies)"),
                 where: Optional[list[str]] = typer.Option(
                     None, "--where", help="NAME=VALUE or NAME=LOW:HIGH: export only the points whose input "
                     "(or status) equals VALUE or lies in [LOW, HIGH]; repeat for several (all must hold); "
                     "with --to"),
                 to: Optional[Path] = typer.Option(None, "--to", help="folder for the exports (default: the "
                                                   "study folder; needed with --where)"),
                 csv: Optional[bool] = typer.Option(None, "--csv/--no-csv", help="write results.csv (default: "
                                                    "up to 200,000 points; the Parquet dataset always)"),
                 partition_by: Optional[str] = typer.Option(
                     None, "--partition-by", help="a column (e.g. controller or an axis) to partition the "
                     "Parquet dataset results.parquet/ by (hive layout; default: one file per 20,000 rows)"),
                 as_json: bool = JSON):
    """Write results.csv, the Parquet dataset results.parquet/, summary.csv and results.html from the
    store, read in chunks (memory does not grow with the study); --where re-exports a subset."""
    from wheeliekit.reports.sweep_pages import export_study
    from wheeliekit.sweeps import study_status

    study_status(out)  # refuses a folder without a study
    selection = _where(where or [])
    if selection and to is None:
        raise ConfigError("--where exports a subset: give the folder it goes to with --to")
    if to is not None and to.resolve() == out.resolve() and selection:
        raise ConfigError("--to must not be the study folder with --where (its full exports live there)")
    files = export_study(out, map_metric, where=selection or None, to=to, csv=csv, partition_by=partition_by)
    if as_json:
        _print_json(files)
        return
    out_console.print(_kv_table("Exported", files))


def _where(items: list[str]) -> dict:
    """--where NAME=VALUE / NAME=LOW:HIGH items as {name: value or (low, high)}; numbers parsed, the
    rest kept as text; a malformed item is one line (ConfigError)."""
    import math

    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise ConfigError(f"--where {item!r} is not allowed; expected NAME=VALUE or NAME=LOW:HIGH, "
                              "e.g. controller=lqr or user.mass=60:80")
        low, colon, high = value.partition(":")
        if colon:
            try:
                bounds = (float(low), float(high))
            except ValueError:
                raise ConfigError(f"--where {item!r}: LOW and HIGH must be numbers") from None
            if not all(math.isfinite(b) for b in bounds) or bounds[0] > bounds[1]:
                raise ConfigError(f"--where {item!r}: expected finite LOW ≤ HIGH")
            out[name.strip()] = bounds
        else:
            try:
                number = float(value)
            except ValueError:
                number = math.nan
            out[name.strip()] = number if math.isfinite(number) else value.strip()
    return out
