"""The rows of ``metrics.csv``: every run's metrics by controller, window and joint, and the file."""

from __future__ import annotations

import csv
import math
import os
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import NamedTuple

from nnsmc_pin.exceptions import EmptyWindowWarning
from nnsmc_pin.metrics.tracking import tracking_metrics
from nnsmc_pin.metrics.window_selection import empty_windows, metric_windows
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.whole_files import written_whole


class MetricsRow(NamedTuple):
    """One line of ``metrics.csv``: one controller, one joint (1-based), one window."""

    controller: str
    joint: int
    window: str
    rmse: float
    max_abs: float
    itae: float
    effort: float
    tv: float
    chattering: float
    saturation: float
    over_capacity: float


METRICS_COLUMNS: tuple[str, ...] = MetricsRow._fields
"""Fields of a metrics row, in order."""

METRICS_UNITS: dict[str, str] = {
    "rmse": "rad",
    "max_abs": "rad",
    "itae": "rad s^2",
    "effort": "N^2 m^2 s",
    "tv": "N m",
    "chattering": "N m",
    "saturation": "fraction of samples",
    "over_capacity": "fraction of samples",
}
"""SI unit of each metric; ``metrics.csv`` writes them in its header, ``rmse [rad]``."""


def metrics_rows(
    results: Iterable[SimulationResult],
    step_time: float | None = None,
    windows: dict[str, tuple[float, float]] | None = None,
    warn: bool = True,
) -> list[MetricsRow]:
    """Tidy metric rows for several runs: by controller, then window, then joint.

    A window too short for metrics (:func:`window_shortfall`) gets NaN in every metric, and an
    :class:`~nnsmc_pin.exceptions.EmptyWindowWarning` that names it, its span and the minimum.

    Args:
        results: The runs; each one's ``controller`` names its rows.
        step_time: Payload change time [s] splitting the windows; each run's own by default.
        windows: Named windows replacing ``before`` and ``after``, see :func:`metric_windows`.
        warn: Whether to warn of each empty window; a caller that reports them itself (from
            :func:`empty_windows`) passes False.
    """
    rows: list[MetricsRow] = []
    for result in results:
        empty = empty_windows(result, step_time, windows)
        for window, (start, stop) in metric_windows(result, step_time, windows).items():
            if window in empty:
                if warn:
                    warnings.warn(
                        EmptyWindowWarning(result.controller, window, empty[window]), stacklevel=2
                    )
                nan = [math.nan] * (len(METRICS_COLUMNS) - 3)
                rows += [MetricsRow(result.controller, j + 1, window, *nan) for j in range(result.nv)]
                continue
            values = tracking_metrics(result, start, stop)
            for joint in range(result.nv):
                rows.append(
                    MetricsRow(
                        result.controller,
                        joint + 1,
                        window,
                        *(float(column[joint]) for column in values),
                    )
                )
    return rows


def write_metrics_csv(rows: Sequence[MetricsRow], path: str | os.PathLike[str]) -> Path:
    """Write ``rows`` to ``path`` and return the path.

    The header names :data:`METRICS_COLUMNS` with their :data:`METRICS_UNITS` (``rmse [rad]``).
    """
    path = Path(path)
    with written_whole(path) as temporary, temporary.open("w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(
            f"{name} [{METRICS_UNITS[name]}]" if name in METRICS_UNITS else name
            for name in METRICS_COLUMNS
        )
        for row in rows:
            writer.writerow(
                [value if isinstance(value, (str, int)) else repr(float(value)) for value in row]
            )
    return path
