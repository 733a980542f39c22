"""Tracking and control-effort metrics: pure functions of logged signals, per joint.

Signals are sampled at times ``t_k`` (a :class:`SimulationResult` row). Each sample stands for the
interval until the next one, ``dt_k = t_(k+1) - t_k`` (the last sample reuses the previous
spacing), so integrals are sums ``sum_k f_k dt_k``. That rule is exact for a torque held between
control samples (zero-order hold), and first order in the spacing for the tracking error.

Every metric is computed per joint, over a window ``[start, stop)`` of the run: the whole run,
before the first payload change and after the last one (:func:`metric_windows`), or the windows a
scenario names. TV and chattering depend on the
sampling of the log: they are measured on the logged torque.

A window that holds fewer samples than :func:`~nnsmc_pin.windows.minimum_window_samples` (100 at
the paper's 1 ms; the rule and its reasons are in :mod:`nnsmc_pin.windows`) has no metrics:
:func:`tracking_metrics` refuses it, and :func:`metrics_rows` reports it as NaN with an
:class:`~nnsmc_pin.exceptions.EmptyWindowWarning`, never as a number computed from a few samples.
"""

from __future__ import annotations

import csv
import math
import os
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError, EmptyWindowWarning
from nnsmc_pin.plant.hydraulics.capacity import TorqueCapacity
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.whole_files import written_whole
from nnsmc_pin.windows import (
    CHATTERING_WINDOW,
    MIN_WINDOW_SAMPLES,
    chattering_span,
    minimum_window_samples,
)

Array = NDArray[np.float64]


def _columns(values: ArrayLike) -> Array:
    array = np.asarray(values, dtype=float)
    return array[:, None] if array.ndim == 1 else array


def sample_intervals(t: ArrayLike) -> Array:
    """``dt_k = t_(k+1) - t_k`` [s], the last one repeating the one before. Shape (T,)."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return np.zeros(t.size)
    dt = np.diff(t)
    return np.append(dt, dt[-1])


def rmse(error: ArrayLike) -> Array:
    """Root mean square ``sqrt(mean_k e_k^2)`` of a sampled error [rad]. Shape (n,).

    Args:
        error: Tracking error. Shape (T, n) or (T,).
    """
    e = _columns(error)
    return np.sqrt(np.mean(e**2, axis=0))


def max_abs_error(error: ArrayLike) -> Array:
    """Largest ``|e_k|`` [rad]. Shape (n,)."""
    return np.max(np.abs(_columns(error)), axis=0)


def itae(t: ArrayLike, error: ArrayLike, start: float | None = None) -> Array:
    """Integral of time-weighted absolute error, ``sum_k (t_k - start) |e_k| dt_k`` [rad s^2].

    Time is counted from the window's start (``t[0]`` by default), so the "after the payload"
    value measures how fast the error dies out after the change. Shape (n,).

    Args:
        t: Sample times [s]. Shape (T,).
        error: Tracking error [rad]. Shape (T, n) or (T,).
        start: Time origin of the weight [s]; ``t[0]`` when None.
    """
    t = np.asarray(t, dtype=float)
    origin = t[0] if start is None else start
    weight = (t - origin) * sample_intervals(t)
    return weight @ np.abs(_columns(error))


def effort(t: ArrayLike, tau: ArrayLike) -> Array:
    """Control effort ``sum_k tau_k^2 dt_k`` [N^2 m^2 s], exact for a zero-order hold. Shape (n,)."""
    return sample_intervals(t) @ (_columns(tau) ** 2)


def total_variation(tau: ArrayLike) -> Array:
    """Total variation ``sum_k |tau_(k+1) - tau_k|`` of the sampled torque [N m]. Shape (n,)."""
    return np.sum(np.abs(np.diff(_columns(tau), axis=0)), axis=0)


def chattering_index(t: ArrayLike, tau: ArrayLike, window: float = CHATTERING_WINDOW) -> Array:
    """RMS of the high-pass part of the torque [N m]: the size of its chattering component.

    ``chattering = sqrt(mean_k (tau_k - tau_avg,k)^2)``, where ``tau_avg`` is the centered moving
    average over ``w = 2 m + 1`` samples, ``m = round(window / (2 dt))``. Only samples whose whole
    averaging span lies inside the signal count, so a window never mixes in torque from outside
    it. A torque that varies slowly compared with ``window`` scores about ``|tau''| window^2 / 24``;
    a square wave of amplitude ``A`` much faster than ``window`` scores about ``A``. NaN when the
    signal is shorter than one span. Shape (n,).

    Args:
        t: Sample times [s], uniformly spaced. Shape (T,).
        tau: Torque [N m]. Shape (T, n) or (T,).
        window: Span of the moving average [s].
    """
    tau = _columns(tau)
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return np.full(tau.shape[1], np.nan)
    span = chattering_span(t[1] - t[0], window)
    half = span // 2
    if tau.shape[0] < span:
        return np.full(tau.shape[1], np.nan)
    cumulative = np.vstack([np.zeros((1, tau.shape[1])), np.cumsum(tau, axis=0)])
    average = (cumulative[span:] - cumulative[:-span]) / span
    high_pass = tau[half : tau.shape[0] - half] - average
    return np.sqrt(np.mean(high_pass**2, axis=0))


def torque_capacity(result: SimulationResult) -> tuple[Array, Array]:
    """``(lowest, highest)`` torque [N m] the actuators could deliver at each sample. (T, n) each.

    On the hydraulic bench the stall torques at the logged ``q``
    (:class:`~nnsmc_pin.plant.hydraulics.capacity.TorqueCapacity`, from the run's metadata; NaN
    for a saved bench run that predates it); with torque sources ``-+ torque_limit`` (infinite
    without limits).
    """
    shape = result.tau_cmd.shape
    fields = result.metadata.get("torque_capacity")
    if fields is not None:
        return TorqueCapacity.from_metadata(fields).bounds(result.q)
    if "valve_saturated" in result.signals:
        return np.full(shape, np.nan), np.full(shape, np.nan)
    limit = np.inf if result.torque_limit is None else np.asarray(result.torque_limit, dtype=float)
    high = np.broadcast_to(limit, shape).astype(float)
    return -high, high


def over_capacity(tau_cmd: ArrayLike, lowest: ArrayLike, highest: ArrayLike) -> Array:
    """Fraction of the samples whose command lies outside ``[lowest, highest]`` [N m]. Shape (n,).

    NaN where the capacity is unknown (NaN). The commanded torque, not the delivered one: what the
    controller asked for that no actuator state could give.
    """
    command = _columns(tau_cmd)
    low, high = _columns(lowest), _columns(highest)
    outside = np.mean((command < low) | (command > high), axis=0)
    return np.where(np.isnan(low).any(axis=0), np.nan, outside)


class JointMetrics(NamedTuple):
    """Metrics of one window, each per joint. Shape (n,) each; units in the functions above."""

    rmse: Array
    max_abs: Array
    itae: Array
    effort: Array
    tv: Array
    chattering: Array
    saturation: Array
    over_capacity: Array


def tracking_metrics(
    result: SimulationResult,
    start: float = 0.0,
    stop: float = np.inf,
    chattering_window: float = CHATTERING_WINDOW,
) -> JointMetrics:
    """All metrics of ``result`` over the samples with ``start <= t < stop`` [s].

    Raises:
        ConfigurationError: The window holds no sample, or fewer than
            :func:`~nnsmc_pin.windows.minimum_window_samples` (100 at 1 ms).
    """
    mask = (result.t >= start) & (result.t < stop)
    if not mask.any():
        raise ConfigurationError(
            f"Metric window [{start}, {stop}) s holds no sample; the run covers "
            f"[{result.t[0]}, {result.t[-1]}] s."
        )
    shortfall = window_shortfall(result, start, stop)
    if shortfall is not None:
        raise ConfigurationError(f"Metric window {shortfall}; widen it or lengthen the run.")
    t, e, tau = result.t[mask], result.error[mask], result.tau[mask]
    if "valve_saturated" in result.signals:  # hydraulic: tau always differs from the command
        saturated = result.signals["valve_saturated"][mask] > 0.0
    else:
        saturated = tau != result.tau_cmd[mask]
    lowest, highest = torque_capacity(result)
    return JointMetrics(
        saturation=np.mean(saturated, axis=0),
        over_capacity=over_capacity(result.tau_cmd[mask], lowest[mask], highest[mask]),
        rmse=rmse(e),
        max_abs=max_abs_error(e),
        itae=itae(t, e, start if np.isfinite(start) else None),
        effort=effort(t, tau),
        tv=total_variation(tau),
        chattering=chattering_index(t, tau, chattering_window),
    )


def _log_period(result: SimulationResult) -> float | None:
    if result.log_period > 0.0:
        return float(result.log_period)
    return float(result.t[1] - result.t[0]) if result.t.size > 1 else None


def window_shortfall(result: SimulationResult, start: float = 0.0, stop: float = np.inf) -> str | None:
    """Why the window ``[start, stop)`` [s] of ``result`` is too short for metrics, or None.

    Returns:
        ``"[start, stop] s holds N logged sample(s) ..."``: the span, the samples it holds of the
        run and the minimum (:func:`~nnsmc_pin.windows.minimum_window_samples`), without a final
        period; None when the window holds at least the minimum.
    """
    mask = (result.t >= start) & (result.t < stop)
    samples = int(np.count_nonzero(mask))
    period = _log_period(result)
    needed = MIN_WINDOW_SAMPLES if period is None else minimum_window_samples(period)
    if samples >= needed:
        return None
    spacing = "" if period is None else f", one every {period:g} s"
    held = (
        f"[{result.t[mask][0]:g}, {result.t[mask][-1]:g}] s{spacing}"
        if samples
        else f"none of the run's [{result.t[0]:g}, {result.t[-1]:g}] s"
    )
    minimum = f"{needed}" if period is None else f"{needed} ({needed * period:g} s)"
    return (
        f"[{start:g}, {stop:g}] s holds {samples} logged sample(s) ({held}), fewer than the "
        f"{minimum} a metric window needs"
    )


def metric_windows(
    result: SimulationResult,
    step_time: float | None = None,
    windows: dict[str, tuple[float, float]] | None = None,
) -> dict[str, tuple[float, float]]:
    """The metric windows ``name -> (start, stop)`` [s]: ``whole``, then the others.

    By default ``before`` is ``[0, first payload change)`` and ``after`` is ``[end of the last
    change, end]``, read from the logged payload mass (a ramp's end, a step's time); without a
    change only ``whole``. ``step_time`` [s] puts both bounds at one time instead, and ``windows``
    (a scenario's ``[metrics] windows``) replaces ``before`` and ``after`` by its own.
    """
    if windows is not None:
        return {"whole": (0.0, np.inf), **windows}
    first = result.payload_step_time if step_time is None else step_time
    last = result.payload_settle_time if step_time is None else step_time
    chosen = {"whole": (0.0, np.inf)}
    if first is not None and last is not None and result.t[0] < first and last <= result.t[-1]:
        chosen["before"] = (0.0, float(first))
        chosen["after"] = (float(last), np.inf)
    return chosen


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


def empty_windows(
    result: SimulationResult,
    step_time: float | None = None,
    windows: dict[str, tuple[float, float]] | None = None,
) -> dict[str, str]:
    """The windows of ``result`` too short for metrics, ``name -> reason`` (:func:`window_shortfall`).

    Arguments as :func:`metric_windows`. The reason ends in ``": its metrics are NaN"``.
    """
    found = {}
    for window, (start, stop) in metric_windows(result, step_time, windows).items():
        shortfall = window_shortfall(result, start, stop)
        if shortfall is not None:
            found[window] = f"{shortfall}: its metrics are NaN"
    return found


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
