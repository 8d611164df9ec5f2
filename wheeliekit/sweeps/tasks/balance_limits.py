"""Task balance/limits: the cells of seed 001's limit tables (6.1–6.4), each a stability limit found
by lock-step bisection on the batch simulator (``robustness.balance_limits.limit_rows``), with the
certified limit (LMIs) beside it unless ``certify = false``, stable by the study's [criterion]
(``sweeps.spec.LimitCriterion``; unset: ``BalanceCriterion()``). The table fixes the points: no axes."""

from __future__ import annotations

import itertools
import time
from typing import Iterator

from wheeliekit.sweeps.records import error_text, record
from wheeliekit.sweeps.tasks.balance import NOISE_SCALE, BalanceTask
from wheeliekit.sweeps.tasks.base import limit_columns

TABLE_METRICS = ("limit", "limit_censored", "printed", "diff", "reason_above", "certified", "certified_censored",
                 "certified_by")
TABLE_COLUMNS = {"table": ("-", "the thesis table the cell belongs to (6.1–6.4)")}


class BalanceLimits(BalanceTask):
    """balance/limits: one point per table cell (controller × mode × condition × quantity)."""

    name = "limits"

    def metric_names(self, spec) -> tuple[str, ...]:
        """TABLE_METRICS: the simulated limit, the printed one, their difference, the certified one."""
        return TABLE_METRICS

    def columns(self, spec) -> dict[str, tuple[str, str]]:
        """The limit columns and the table's name."""
        return {**limit_columns(spec), **TABLE_COLUMNS}

    def check_layout(self, spec) -> None:
        """The study names its table and has no axes or samples (the table fixes its cells)."""
        if spec.table is None:
            raise ValueError("table: a limits study names the table: 6.1, 6.2, 6.3 or 6.4")
        if spec.axes or spec.sampling:
            raise ValueError("a limits study has no [[axes]] or [sampling]: the table fixes its cells")

    def cells(self, spec) -> Iterator[dict]:
        """Each controller × mode × the table's cells in that mode: controller, mode, table,
        condition, quantity."""
        from wheeliekit.robustness.balance_limits import limit_cases
        for controller, mode in itertools.product(spec.controllers, spec.modes):
            for cell in limit_cases(spec.table, mode):
                yield {"controller": controller, "mode": mode, "table": spec.table,
                       "condition": cell["condition"], "quantity": cell["quantity"]}

    def summary(self, frame):
        """Rows controller × quantity, columns mode-condition, as the thesis prints them."""
        from wheeliekit.robustness.balance_limits import thesis_layout
        return thesis_layout(frame[frame["status"] == "done"])

    def evaluate(self, ctx, chunk: list[dict], keep: tuple[str, ...]) -> list[dict]:
        """The chunk's cells grouped by controller × mode, each group one ``limit_rows`` call (its
        wall time shared by its cells); a group that fails records each of its cells as failed."""
        from wheeliekit.robustness.balance_limits import limit_rows

        spec, out = ctx.spec, []
        groups: dict = {}
        for p in chunk:
            groups.setdefault((p["inputs"]["controller"], p["inputs"]["mode"]), []).append(p)
        sigma = [spec.sensor_noise * s for s in NOISE_SCALE] if spec.sensor_noise else None
        criterion = spec.criterion.balance_criterion() if spec.criterion is not None else None
        for (controller, mode), members in groups.items():
            start = time.perf_counter()
            cells = {(m["inputs"]["condition"], m["inputs"]["quantity"]): m["point_id"] for m in members}
            try:
                rows = limit_rows(spec.table, ctx.controller(controller, mode), mode, ctx.base, set(cells),
                                  criterion=criterion, noise_sigma=sigma, certify=spec.certify)
                by_cell = {(r["condition"], r["quantity"]): r for r in rows}
                results = [("done", {k: by_cell[c].get(k) for k in keep}, "") for c in cells]
            except Exception as exc:  # the whole group failed: record each point with the reason
                results = [("failed", {}, error_text(exc))] * len(cells)
            wall = (time.perf_counter() - start) / max(1, len(cells))
            for (cell, pid), (status, metrics, error) in zip(cells.items(), results):
                out.append(record(pid, status, metrics, error, wall))
        return out


TASK = BalanceLimits()
