"""The metric windows of a run, and why a window is too short for metrics.

A window that holds fewer samples than :func:`~nnsmc_pin.windows.minimum_window_samples` (100 at
the paper's 1 ms; the rule and its reasons are in :mod:`nnsmc_pin.windows`) has no metrics.
"""

from __future__ import annotations

import numpy as np

from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.windows import MIN_WINDOW_SAMPLES, minimum_window_samples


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
