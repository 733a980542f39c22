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

The package, one concept a module: :mod:`.signals` (the measures of a sampled signal),
:mod:`.capacity` (what the actuators could deliver), :mod:`.window_selection` (the windows and
which are too short), :mod:`.tracking` (every metric of one window) and :mod:`.rows` (the rows of
``metrics.csv``, and the file).
"""

from nnsmc_pin.metrics.capacity import over_capacity, torque_capacity
from nnsmc_pin.metrics.rows import (
    METRICS_COLUMNS,
    METRICS_UNITS,
    MetricsRow,
    metrics_rows,
    write_metrics_csv,
)
from nnsmc_pin.metrics.signals import (
    chattering_index,
    effort,
    itae,
    max_abs_error,
    rmse,
    sample_intervals,
    total_variation,
)
from nnsmc_pin.metrics.tracking import JointMetrics, tracking_metrics
from nnsmc_pin.metrics.window_selection import empty_windows, metric_windows, window_shortfall

__all__ = [
    "JointMetrics",
    "METRICS_COLUMNS",
    "METRICS_UNITS",
    "MetricsRow",
    "chattering_index",
    "effort",
    "empty_windows",
    "itae",
    "max_abs_error",
    "metric_windows",
    "metrics_rows",
    "over_capacity",
    "rmse",
    "sample_intervals",
    "torque_capacity",
    "total_variation",
    "tracking_metrics",
    "window_shortfall",
    "write_metrics_csv",
]
