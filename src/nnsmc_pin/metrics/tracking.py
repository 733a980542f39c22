"""All metrics of one window of a run, per joint (:class:`JointMetrics`)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.metrics.capacity import over_capacity, torque_capacity
from nnsmc_pin.metrics.signals import (
    chattering_index,
    effort,
    itae,
    max_abs_error,
    rmse,
    total_variation,
)
from nnsmc_pin.metrics.window_selection import window_shortfall
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.windows import CHATTERING_WINDOW

Array = NDArray[np.float64]


class JointMetrics(NamedTuple):
    """Metrics of one window, each per joint. Shape (n,) each; units in each metric's function."""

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
