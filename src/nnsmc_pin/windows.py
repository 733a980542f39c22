"""The shortest metric window: one rule for the scenario loader, the command line, sweeps and metrics.

A window ``[start, stop)`` of a run logged every ``period`` seconds holds the samples
``k period`` with ``start <= k period < min(stop, duration)``. Its metrics are reported only when it
holds at least :func:`minimum_window_samples` of them:

- 100 samples (:data:`MIN_WINDOW_SAMPLES`). ITAE and the effort are sums ``sum_k f_k dt_k``, first
  order in the spacing: a window's true start and end fall anywhere within a sample interval, so
  its sums are off by up to one sample's share, ``1/N`` of the window. 100 samples bound that at
  1 %. With one sample, ITAE and the effort are 0 and the total variation is 0, whatever the run did.
- two spans of the chattering index's moving average (:data:`CHATTERING_WINDOW`, ``2 m + 1``
  samples), so that at least half of the window's samples enter it. At the paper's 1 ms period the
  100 samples decide (0.1 s); at a 0.1 ms log, the average's 201 samples do (40 ms).

This module depends on nothing else in the package, so that the scenario loader (below the
simulation) and the metrics (above it) share it.
"""

from __future__ import annotations

import math

CHATTERING_WINDOW = 0.02
"""Span of the moving average that separates chattering from the torque's trend [s]."""

MIN_WINDOW_SAMPLES = 100
"""Fewest logged samples a metric window may hold, whatever the period; see the module docstring."""

_TOLERANCE = 1e-9
"""Relative slack on ``time / period``: logged times are ``k dt`` in floating point."""


def chattering_span(period: float, window: float = CHATTERING_WINDOW) -> int:
    """Samples ``2 m + 1`` of the chattering average, ``m = round(window / (2 period))``."""
    return 2 * max(1, int(round(window / (2.0 * period)))) + 1


def minimum_window_samples(period: float) -> int:
    """Fewest samples a window of a log sampled every ``period`` [s] may hold."""
    return max(MIN_WINDOW_SAMPLES, 2 * chattering_span(period))


def window_samples(start: float, stop: float, duration: float, period: float) -> int:
    """Logged samples ``k period`` with ``start <= k period < min(stop, duration)``."""
    end = min(stop, duration)
    first = math.ceil(start / period - _TOLERANCE)
    last = math.ceil(end / period - _TOLERANCE)
    return max(0, last - max(first, 0))


def short_window(start: float, stop: float, duration: float, period: float) -> str | None:
    """Why the window ``[start, stop)`` of a ``duration`` [s] run is too short, or None.

    Args:
        start: Window start [s].
        stop: Window end [s], may be ``inf``.
        duration: Simulated time of the run [s].
        period: Spacing of the logged samples [s].

    Returns:
        A sentence (no final period) that names the span, the samples it holds and the minimum.
    """
    if start >= duration:
        return f"starts at {start:g} s, at or after the end of the run ({duration:g} s)"
    samples = window_samples(start, stop, duration, period)
    needed = minimum_window_samples(period)
    if samples >= needed:
        return None
    end = min(stop, duration)
    return (
        f"[{start:g}, {stop:g}] s holds {samples} logged sample(s) of the {duration:g} s run "
        f"([{start:g}, {end:g}) s, one every {period:g} s), fewer than the {needed} "
        f"({needed * period:g} s) a metric window needs"
    )
