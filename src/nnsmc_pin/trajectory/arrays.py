"""Arrays of reference data, checked: finite numbers, increasing times, one column per joint.

Each check raises :class:`~nnsmc_pin.exceptions.ReferenceDataError` naming the array and showing
(a short form of) the offending value.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ReferenceDataError


def finite_samples(value: object, name: str, ndim: int) -> NDArray[np.float64]:
    """``value`` as a finite float array of ``ndim`` dimensions, or a :class:`ReferenceDataError`."""
    try:
        array = np.array(value, dtype=float)  # a copy: the reference freezes its arrays
    except (TypeError, ValueError) as e:
        raise ReferenceDataError(
            f"{name} must be numbers of {ndim} dimension(s), got {short_repr(value)} ({e})."
        ) from e
    if array.ndim != ndim:
        raise ReferenceDataError(
            f"{name} must have {ndim} dimension(s), got shape {array.shape}: {short_repr(array)}."
        )
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        index = tuple(int(i) for i in bad[0])
        raise ReferenceDataError(
            f"{name}{list(index)} = {array[index]} is not finite: replace NaN and inf with "
            "measured values, or drop the sample."
        )
    return array


def sample_times(value: object, name: str) -> NDArray[np.float64]:
    """Sample times [s]: a finite, strictly increasing vector of at least 2 entries."""
    times = finite_samples(value, name, 1)
    if times.size < 2:
        raise ReferenceDataError(
            f"{name} needs at least 2 samples to interpolate between, got {times.size}: {times}."
        )
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        i = int(np.argmax(steps <= 0.0))
        raise ReferenceDataError(
            f"{name} must increase strictly [s]: {name}[{i + 1}] = {float(times[i + 1])!r} follows "
            f"{name}[{i}] = {float(times[i])!r}. Sort the samples by time and merge repeated times."
        )
    return times


def joint_samples(value: object, name: str, count: int, dof: int | None = None) -> NDArray[np.float64]:
    """Per-sample joint values: finite, shape (count, n), n >= 1 (or n = ``dof`` if given)."""
    array = finite_samples(value, name, 2)
    expected = "n" if dof is None else str(dof)
    if array.shape[0] != count or array.shape[1] < 1 or (dof is not None and array.shape[1] != dof):
        raise ReferenceDataError(
            f"{name} must have shape ({count}, {expected}), one row of joint values per time, got "
            f"shape {array.shape}."
        )
    return array


def short_repr(value: object, length: int = 120) -> str:
    """``repr(value)``, cut to ``length`` characters for a message."""
    text = repr(value)
    return text if len(text) <= length else text[: length - 3] + "..."
