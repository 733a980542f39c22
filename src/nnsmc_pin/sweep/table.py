"""The tidy table of a sweep and its summaries.

One row per run x joint x window x metric (:data:`TABLE_COLUMNS`), the run's parameters as
columns; a run that diverged or failed has a single row with an empty metric and a NaN value.
A window too short for metrics (:func:`nnsmc_pin.windows.minimum_window_samples`) has NaN values
and, in ``note``, ``empty window:`` and why; it scores NaN, so it is never ranked. Units are SI, as
in :mod:`nnsmc_pin.metrics`.

Summaries rank runs by one *score* per run: a metric of one window combined over the joints
(:data:`JOINT_COMBINATION`): for RMSE the root-sum-square, i.e. the RMS of the error vector's norm.
A diverged or failed run scores +inf, so it loses every comparison and is its controller's worst case.

Why the summaries use plain Python and numpy, not pandas. pandas is not a dependency, and a
groupby would not earn it one:

* ``nnsmc-pin`` builds its ``sweep`` sub-command with every invocation (``cli.py`` imports
  :mod:`nnsmc_pin.sweep`), so a pandas import here would cost every command, ``compare`` included,
  its import time (several times numpy's), and ``pip install .`` a second large compiled wheel, for
  about forty lines.
* The summaries group one score per run (thousands at most), not the tidy table, and their rules are
  the substance: a failed run is +inf (counted in ``failed``, the worst case, never a win), a NaN
  score is left out of median, p90, worst and wins but counted in ``undefined``, p90 is over finite
  scores, the worst run is the first maximum and a tied win goes to the first controller name in
  sort order. pandas' ``skipna`` drops NaN but keeps inf, ``idxmax`` breaks ties by position and
  ``groupby`` sorts its keys unless told not to, so each rule would need the same explicit masks.

pandas belongs one step later: ``table.csv`` (and ``table.parquet`` with pyarrow, the ``tables``
extra) is tidy, one observation per row, for ``pandas.read_csv`` or ``read_parquet``.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import cast

import numpy as np

from nnsmc_pin.sweep.axes import AXES, HYDRAULIC_AXES
from nnsmc_pin.sweep.record import RunRecord
from nnsmc_pin.whole_files import write_text_whole, written_whole

RUN_COLUMNS: tuple[str, ...] = (
    "run_id",
    "controller",
    *AXES,
    "replicate",
    "seed",
    "status",
    "error",
    "diverged_time",
)
"""The run's columns, repeated on each of its rows."""
TABLE_COLUMNS: tuple[str, ...] = (*RUN_COLUMNS, "joint", "window", "metric", "value", "note")
"""Columns of ``table.csv``, in order. ``note`` is empty, or says why a value is NaN."""

JOINT_COMBINATION = {
    "rmse": "rss",
    "max_abs": "max",
    "itae": "sum",
    "effort": "sum",
    "tv": "sum",
    "chattering": "rss",
}
"""How :func:`run_scores` combines a metric over the joints: root-sum-square, max or sum."""

Row = dict[str, object]


def tidy_rows(records: Sequence[RunRecord]) -> list[Row]:
    """The table as a list of rows (dictionaries keyed by :data:`TABLE_COLUMNS`)."""
    rows: list[Row] = []
    for record in records:
        run: Row = {
            "run_id": record.run.run_id,
            **record.run.parameters(),
            "status": record.status,
            "error": record.error,
            "diverged_time": record.diverged_time,
        }
        if record.status != "ok":
            failed = {"joint": None, "window": "", "metric": "", "value": math.nan, "note": ""}
            rows.append({**run, **failed})
            continue
        notes = {window: f"empty window: {reason}" for window, reason in record.empty_windows}
        for joint, window, metric, value in record.metrics:
            rows.append(
                {
                    **run,
                    "joint": joint,
                    "window": window,
                    "metric": metric,
                    "value": value,
                    "note": notes.get(window, ""),
                }
            )
    return rows


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def write_table(rows: Sequence[Row], out: str | os.PathLike[str], parquet: bool = True) -> list[Path]:
    """Write ``out/table.csv``, and ``out/table.parquet`` when pyarrow is installed (``tables`` extra).

    Floats are written with ``repr``, so the CSV round-trips every value exactly.

    Returns:
        The files written.
    """
    out = Path(out)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(TABLE_COLUMNS)
    for row in rows:
        writer.writerow([_cell(row[column]) for column in TABLE_COLUMNS])
    paths = [out / "table.csv"]
    write_text_whole(paths[0], buffer.getvalue())
    if parquet:
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            return paths
        with written_whole(out / "table.parquet") as temporary:
            pq.write_table(pa.Table.from_pylist([dict(row) for row in rows]), temporary)
        paths.append(out / "table.parquet")
    return paths


_INT_COLUMNS = ("replicate", "seed", "joint")
_FLOAT_COLUMNS = (*AXES, "diverged_time", "value")


def read_table(path: str | os.PathLike[str]) -> list[Row]:
    """Read ``table.csv`` back into typed rows, as :func:`tidy_rows` makes them."""
    rows = []
    with Path(path).open(newline="", encoding="utf-8") as stream:
        for raw in csv.DictReader(stream):
            row: Row = dict(raw)
            for column in _INT_COLUMNS:
                row[column] = int(raw[column]) if raw[column] else None
            for column in _FLOAT_COLUMNS:
                row[column] = float(raw[column]) if raw[column] else None
            rows.append(row)
    return rows


def run_scores(records: Sequence[RunRecord], metric: str = "rmse", window: str = "whole") -> list[float]:
    """One score per record (+inf unless ``ok``), the metric combined over joints."""
    how = JOINT_COMBINATION[metric]
    scores = []
    for record in records:
        values = [v for _, w, m, v in record.metrics if w == window and m == metric]
        if record.status != "ok" or not values:
            scores.append(math.inf)
        elif how == "rss":
            scores.append(math.sqrt(sum(v * v for v in values)))
        elif how == "max":
            scores.append(max(values))
        else:
            scores.append(sum(values))
    return scores


def controller_summary(
    records: Sequence[RunRecord], metric: str = "rmse", window: str = "whole"
) -> list[Row]:
    """Per controller: runs, failures, median / 90th percentile / worst score, and the worst run.

    ``failed`` counts the runs that scored +inf (diverged or failed); ``undefined`` counts the
    finished runs whose score is NaN, which are left out of the median, p90 and worst case.
    """
    scores = run_scores(records, metric, window)
    by_controller: dict[str, list[tuple[float, RunRecord]]] = defaultdict(list)
    for score, record in zip(scores, records):
        by_controller[record.run.controller].append((score, record))
    summary = []
    for controller, items in by_controller.items():
        values = np.array([score for score, _ in items])
        finite = values[np.isfinite(values)]
        # A NaN score (e.g. chattering on a window too short for it) is left out of the ranking:
        # max() and np.median would otherwise depend on the order of the runs or return NaN.
        scored = [item for item in items if not math.isnan(item[0])]
        worst_score, worst = max(scored, key=lambda item: item[0]) if scored else (math.nan, items[0][1])
        ranked = values[~np.isnan(values)]
        summary.append(
            {
                "controller": controller,
                "runs": len(items),
                "failed": int(np.sum(np.isinf(values))),
                "undefined": int(np.sum(np.isnan(values))),
                "median": float(np.median(ranked)) if ranked.size else math.nan,
                "p90": float(np.quantile(finite, 0.9)) if finite.size else math.nan,
                "worst": worst_score,
                "worst_run": worst.run,
                "worst_status": worst.status,
            }
        )
    return summary


def wins_by(
    records: Sequence[RunRecord], axis: str = "payload_mass", metric: str = "rmse", window: str = "whole"
) -> dict[float, dict[str, tuple[float, float]]]:
    """Per value of ``axis``: for each controller, its median score and the fraction of wins.

    A *win* is the lowest score among the controllers at one grid point (all axes and the
    replicate equal); a point where every controller failed has no winner. NaN scores are left
    out of both the wins and the medians.

    Returns:
        ``{axis value: {controller: (median score, fraction of points won)}}``.
    """
    scores = run_scores(records, metric, window)
    index = AXES.index(axis)
    points: dict[tuple[object, ...], list[tuple[float, str]]] = defaultdict(list)
    values: dict[float, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for score, record in zip(scores, records):
        axis_value = cast(float, record.run.point[index])
        controller_values = values[axis_value][record.run.controller]
        if math.isnan(score):
            continue
        points[record.run.point].append((score, record.run.controller))
        controller_values.append(score)
    wins: dict[float, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    contested: dict[float, int] = defaultdict(int)
    for point, entries in points.items():
        best = min(entries) if entries else (math.inf, "")
        if math.isfinite(best[0]):
            point_value = cast(float, point[index])
            wins[point_value][best[1]] += 1
            contested[point_value] += 1
    table = {}
    for value in sorted(values):
        table[value] = {
            controller: (
                float(np.median(controller_scores)) if controller_scores else math.nan,
                wins[value][controller] / contested[value] if contested[value] else 0.0,
            )
            for controller, controller_scores in values[value].items()
        }
    return table


def format_summary(records: Sequence[RunRecord], metric: str = "rmse", window: str = "whole") -> str:
    """A text summary: per controller distribution and worst case, then who wins per payload mass.

    Scores are printed in [deg] for RMSE and max ``|e|`` (the table keeps radians).
    """
    to_unit = math.degrees if metric in ("rmse", "max_abs") else float
    unit = "deg" if metric in ("rmse", "max_abs") else "SI"
    lines = [
        f"Score: {metric} over the {window!r} window, combined over joints "
        f"({JOINT_COMBINATION[metric]}), in [{unit}]; failed runs score inf.",
        "",
    ]
    header = (
        f"{'controller':<14s} {'runs':>5s} {'failed':>6s} {'median':>10s} {'p90':>10s} "
        f"{'worst':>10s}  worst case"
    )
    lines += [header, "-" * len(header)]
    summary = controller_summary(records, metric, window)
    for row in summary:
        run = row["worst_run"]
        # The hydraulic factors only where they differ from 1, as in the run ids.
        case = ", ".join(
            f"{axis}={getattr(run, axis):g}"
            for axis in AXES
            if axis not in HYDRAULIC_AXES or getattr(run, axis) != 1.0
        )
        lines.append(
            f"{row['controller']:<14s} {row['runs']:>5d} {row['failed']:>6d} "
            f"{to_unit(cast(float, row['median'])):>10.4g} {to_unit(cast(float, row['p90'])):>10.4g} "
            f"{to_unit(cast(float, row['worst'])):>10.4g}  {row['worst_status']}: {case}"
        )
    undefined = [f"{row['controller']} {row['undefined']}" for row in summary if row["undefined"]]
    if undefined:
        lines.append(
            "NaN scores, left out of median, p90, worst and wins (an empty window; the note "
            f"column of table.csv says why): {', '.join(undefined)}."
        )
    for axis in ("payload_mass", "mass_scale", "friction_scale", "position_noise", *HYDRAULIC_AXES):
        table = wins_by(records, axis, metric, window)
        if len(table) < 2 and axis != "payload_mass":
            continue
        controllers = list(next(iter(table.values())))
        lines += ["", f"By {axis}: median score [{unit}] / fraction of grid points won"]
        lines.append(f"{axis:>16s} " + " ".join(f"{c:>18s}" for c in controllers))
        for value, entries in table.items():
            cells = []
            for controller in controllers:
                median, won = entries.get(controller, (math.nan, 0.0))
                cells.append(f"{to_unit(median):>10.4g} / {100 * won:4.0f}%")
            winner = max(entries, key=lambda c: entries[c][1])
            if entries[winner][1] == 0.0:  # no point of this value had a finite score
                winner = "none: no run finished"
            lines.append(
                f"{value:>16g} " + " ".join(f"{cell:>18s}" for cell in cells) + f"   -> {winner}"
            )
    return "\n".join(lines)
