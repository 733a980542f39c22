"""Filtering and differentiation of identification data, with the settings recorded.

:func:`prepare` filters with a zero-phase Butterworth low-pass (``scipy.signal.filtfilt``, forward
and backward: no lag, the order doubled) and differentiates by second-order central differences
(``numpy.gradient``): the velocity from the filtered positions (or the filtered logged velocity
when the data have one), the acceleration from the filtered velocity. Its settings are recorded
in :attr:`IdentificationData.filtering`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from nnsmc_pin.exceptions import IdentificationError
from nnsmc_pin.identification.data import IdentificationData


def prepare(
    data: IdentificationData,
    cutoff_hz: float | None = 10.0,
    order: int = 4,
    trim: float | None = None,
    stride: int = 1,
) -> IdentificationData:
    """Filter, differentiate and thin the data for the regressor.

    Args:
        data: Raw samples, uniformly spaced in time.
        cutoff_hz: The Butterworth low-pass's cut-off [Hz], applied forward and backward to q, to a
            logged v and to tau; None: no filter (noiseless data).
        order: The filter's order (each pass; the zero-phase result has twice its roll-off).
        trim: Time cut at each end [s], where the filter's and the differences' edges are;
            by default three periods of the cut-off (none without a filter).
        stride: Keep every ``stride``-th sample after differentiating (fewer regressor rows).

    Raises:
        IdentificationError: Non-uniform sampling, a cut-off at or above the Nyquist frequency, a
            bad order or stride, or too few samples left.
    """
    import scipy.signal  # here, not at the top: the CLI's start imports no scipy

    where = data.source or "the data"
    if data.samples < 8:
        raise IdentificationError(f"{where}: {data.samples} samples; identification needs many more.")
    steps = np.diff(data.t)
    dt = float(np.median(steps))
    if np.max(np.abs(steps - dt)) > 1e-6 * dt:
        worst = int(np.argmax(np.abs(steps - dt)))
        raise IdentificationError(
            f"{where}: samples are not uniformly spaced (step {float(steps[worst])!r} s at sample "
            f"{worst} against {dt:g} s); resample the data on a uniform time grid first."
        )
    if order < 1 or stride < 1:
        raise IdentificationError(f"order and stride must be >= 1, got order {order}, stride {stride}.")
    nyquist = 0.5 / dt
    q, tau, v = data.q, data.tau, data.v
    if cutoff_hz is not None:
        if not 0.0 < cutoff_hz < nyquist:
            raise IdentificationError(
                f"The cut-off {cutoff_hz!r} Hz must lie in (0, {nyquist:g}) Hz, the Nyquist "
                f"frequency of the {dt:g} s sampling."
            )
        b, a = scipy.signal.butter(order, cutoff_hz / nyquist)
        padding = 3 * max(len(a), len(b))
        if data.samples <= padding:
            raise IdentificationError(f"{where}: {data.samples} samples are too few for the filter.")
        q = scipy.signal.filtfilt(b, a, q, axis=0)
        tau = scipy.signal.filtfilt(b, a, tau, axis=0)
        if v is not None:
            v = scipy.signal.filtfilt(b, a, v, axis=0)
    velocity = np.gradient(q, data.t, axis=0) if v is None else v
    acceleration = np.gradient(velocity, data.t, axis=0)
    cut = trim if trim is not None else (3.0 / cutoff_hz if cutoff_hz is not None else 0.0)
    edge = int(np.ceil(cut / dt - 1e-9)) if cut > 0.0 else 1  # the differences' edges, at least
    keep = slice(edge, data.samples - edge, stride)
    if len(range(*keep.indices(data.samples))) < 2:
        raise IdentificationError(
            f"{where}: trimming {cut:g} s at each end leaves no samples of {data.t[-1] - data.t[0]:g} s."
        )
    settings = {
        "filter": "none" if cutoff_hz is None else "butterworth, zero-phase (scipy.signal.filtfilt)",
        "cutoff_hz": cutoff_hz,
        "order": order,
        "differentiation": "central differences (numpy.gradient), "
        + ("v from filtered q" if data.v is None else "v filtered as logged")
        + ", a from v",
        "trim_s": cut,
        "stride": stride,
        "sample_period_s": dt,
    }
    return replace(
        data,
        t=data.t[keep],
        q=q[keep],
        v=velocity[keep],
        a=acceleration[keep],
        tau=tau[keep],
        filtering=settings,
    )
