"""Measures of one sampled signal per joint: error norms, effort, variation, chattering.

Each sample stands for the interval until the next one, ``dt_k = t_(k+1) - t_k`` (the last sample
reuses the previous spacing), so integrals are sums ``sum_k f_k dt_k``: exact for a torque held
between control samples (zero-order hold), first order in the spacing for the tracking error.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.windows import CHATTERING_WINDOW, chattering_span

Array = NDArray[np.float64]


def joint_columns(values: ArrayLike) -> Array:
    """``values`` as float columns, one per joint: a 1-D signal becomes one column. Shape (T, n)."""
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
    e = joint_columns(error)
    return np.sqrt(np.mean(e**2, axis=0))


def max_abs_error(error: ArrayLike) -> Array:
    """Largest ``|e_k|`` [rad]. Shape (n,)."""
    return np.max(np.abs(joint_columns(error)), axis=0)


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
    return weight @ np.abs(joint_columns(error))


def effort(t: ArrayLike, tau: ArrayLike) -> Array:
    """Control effort ``sum_k tau_k^2 dt_k`` [N^2 m^2 s], exact for a zero-order hold. Shape (n,)."""
    return sample_intervals(t) @ (joint_columns(tau) ** 2)


def total_variation(tau: ArrayLike) -> Array:
    """Total variation ``sum_k |tau_(k+1) - tau_k|`` of the sampled torque [N m]. Shape (n,)."""
    return np.sum(np.abs(np.diff(joint_columns(tau), axis=0)), axis=0)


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
    tau = joint_columns(tau)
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
