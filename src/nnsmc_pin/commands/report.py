"""How the commands print results: metrics table, saturation warnings, simulation progress."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager

import numpy as np

from nnsmc_pin.exceptions import EmptyWindowWarning
from nnsmc_pin.metrics import MetricsRow, empty_windows, metrics_rows
from nnsmc_pin.simulation.result import SimulationResult


def format_metrics(rows: Sequence[MetricsRow]) -> str:
    """The metrics as a text table; errors in [deg] for reading, the CSV keeps SI units."""
    header = (
        f"{'controller':<10s} {'joint':>5s} {'window':<7s} {'rmse[deg]':>10s} {'max|e|[deg]':>11s} "
        f"{'itae[rad s^2]':>13s} {'effort[N2m2s]':>13s} {'tv[N m]':>10s} {'chatter[N m]':>12s} "
        f"{'sat[%]':>6s}"
    )
    lines = [header, "-" * len(header)]
    for row in rows:
        lines.append(
            f"{row.controller:<10s} {row.joint:>5d} {row.window:<7s} {math.degrees(row.rmse):>10.4f} "
            f"{math.degrees(row.max_abs):>11.4f} {row.itae:>13.4g} {row.effort:>13.4g} "
            f"{row.tv:>10.4g} {row.chattering:>12.4g} {100 * row.saturation:>6.1f}"
        )
    return "\n".join(lines)


def saturation_warnings(results: Iterable[SimulationResult]) -> list[str]:
    """One warning line per run whose actuators limited its commands."""
    lines = []
    for result in results:
        fraction = result.saturation
        if fraction.any():
            limits = result.torque_limit
            joints = ", ".join(
                f"joint {j + 1} in {100 * fraction[j]:.1f} % of the samples"
                + ("" if limits is None else f" (limit {limits[j]:g} N m)")
                for j in np.flatnonzero(fraction)
            )
            lines.append(f"warning: {result.controller} saturated its actuators: {joints}")
    return lines


def rows_and_empty_windows(
    results: Iterable[SimulationResult], windows: dict[str, tuple[float, float]] | None = None
) -> tuple[list[MetricsRow], list[str]]:
    """The metric rows of ``results``, and one warning line per window too short for metrics.

    Such a window's rows are NaN (:func:`~nnsmc_pin.metrics.metrics_rows`); the lines say why.
    """
    results = list(results)
    lines = [
        f"warning: {EmptyWindowWarning(result.controller, window, reason)}"
        for result in results
        for window, reason in empty_windows(result, windows=windows).items()
    ]
    return metrics_rows(results, windows=windows, warn=False), lines


@contextmanager
def progress_bar(label: str) -> Iterator[Callable[[float], None] | None]:
    """A tqdm bar on standard error, fed with completed fractions; None when stderr is no terminal.

    The bar is erased when done or interrupted: the summary or the interruption line follows.
    """
    if not sys.stderr.isatty():
        yield None
        return
    from tqdm import tqdm

    with tqdm(total=1000, desc=label, unit="‰", leave=False, dynamic_ncols=True) as bar:

        def advance(fraction: float) -> None:
            bar.update(max(0, round(1000 * fraction) - bar.n))

        yield advance
