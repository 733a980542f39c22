"""How the commands print results: metrics table, saturation warnings, simulation progress."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager

import numpy as np

from nnsmc_pin.exceptions import EmptyWindowWarning
from nnsmc_pin.metrics import MetricsRow, empty_windows, metrics_rows, over_capacity, torque_capacity
from nnsmc_pin.simulation.result import SimulationResult


def format_metrics(rows: Sequence[MetricsRow]) -> str:
    """The metrics as a text table; errors in [deg] for reading, the CSV keeps SI units."""
    header = (
        f"{'controller':<10s} {'joint':>5s} {'window':<7s} {'rmse[deg]':>10s} {'max|e|[deg]':>11s} "
        f"{'itae[rad s^2]':>13s} {'effort[N2m2s]':>13s} {'tv[N m]':>10s} {'chatter[N m]':>12s} "
        f"{'sat[%]':>6s} {'cap[%]':>6s}"
    )
    lines = [header, "-" * len(header)]
    for row in rows:
        lines.append(
            f"{row.controller:<10s} {row.joint:>5d} {row.window:<7s} {math.degrees(row.rmse):>10.4f} "
            f"{math.degrees(row.max_abs):>11.4f} {row.itae:>13.4g} {row.effort:>13.4g} "
            f"{row.tv:>10.4g} {row.chattering:>12.4g} {100 * row.saturation:>6.1f} "
            f"{100 * row.over_capacity:>6.1f}"
        )
    return "\n".join(lines)


def saturation_warnings(results: Iterable[SimulationResult]) -> list[str]:
    """One warning line per run whose actuators limited its commands.

    With torque sources: the joints whose torque or rate limit acted, with the torque limit where
    it is finite. On the hydraulic bench: the joints whose valve command saturated, and those
    whose command exceeded the actuators' capacity (:func:`~nnsmc_pin.metrics.torque_capacity`),
    with that capacity.
    """
    lines = []
    for result in results:
        if "valve_saturated" in result.signals:
            line = _bench_warning(result)
        else:
            line = _source_warning(result)
        if line:
            lines.append(f"warning: {result.controller} {line}")
    return lines


def _source_warning(result: SimulationResult) -> str:
    fraction = result.saturation
    if not fraction.any():
        return ""
    limits = result.torque_limit
    rate = result.metadata.get("actuators", {}).get("rate_limit") is not None

    def limit(j: int) -> str:
        if limits is not None and math.isfinite(limits[j]):
            return f" (limit {limits[j]:g} N m)"
        return " (its rate limit)" if rate else ""

    joints = ", ".join(
        f"joint {j + 1} in {_percent(fraction[j])} of the samples{limit(int(j))}"
        for j in np.flatnonzero(fraction)
    )
    return f"saturated its actuators: {joints}"


def _bench_warning(result: SimulationResult) -> str:
    valves = result.saturation
    lowest, highest = torque_capacity(result)
    beyond = over_capacity(result.tau_cmd, lowest, highest)
    parts = []
    if valves.any():
        joints = ", ".join(
            f"joint {j + 1} in {_percent(valves[j])} of the samples" for j in np.flatnonzero(valves)
        )
        parts.append(f"saturated its valves: {joints}")
    exceeded = np.flatnonzero(np.nan_to_num(beyond) > 0.0)
    if exceeded.size:
        joints = ", ".join(
            f"joint {j + 1} in {_percent(beyond[j])} of the samples "
            f"({_capacity_text(result.q[:, j], lowest[:, j], highest[:, j])})"
            for j in exceeded
        )
        parts.append(f"commanded more than its actuators' capacity: {joints}")
    return "; it ".join(parts)


def _percent(fraction: float) -> str:
    """``12.3 %``; two significant digits below 0.1 %, so one sample in 20 000 is not ``0.0 %``."""
    percent = 100.0 * float(fraction)
    return f"{percent:.1f} %" if percent >= 0.1 else f"{percent:.2g} %"


def _capacity_text(q: np.ndarray, lowest: np.ndarray, highest: np.ndarray) -> str:
    """``capacity -20 to +20 N m``, or at the run's extreme angles where it varies with them."""
    scale = max(float(np.abs(lowest).max()), float(np.abs(highest).max()), 1e-300)
    if max(np.ptp(lowest), np.ptp(highest)) <= 1e-9 * scale:
        return f"capacity {lowest[0]:+.3g} to {highest[0]:+.3g} N m"
    ends = (int(np.argmin(q)), int(np.argmax(q)))
    return "capacity " + ", ".join(
        f"{lowest[k]:+.3g} to {highest[k]:+.3g} N m at {math.degrees(q[k]):.0f} deg" for k in ends
    )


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
