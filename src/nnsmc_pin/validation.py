"""Checks of user-supplied arrays, shared by every layer."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError, StateError


def finite_array(
    value: ArrayLike, name: str, shape: tuple[int, ...] | None = None
) -> NDArray[np.float64]:
    """Return ``value`` as a float array, checking that it is finite and has ``shape``.

    Args:
        value: A number or array-like.
        name: Name used in the error message, e.g. ``"q"``.
        shape: Required shape, or None for any shape.

    Raises:
        StateError: The value is not real-valued (complex, text), not finite, or of the wrong shape.
    """
    try:
        raw = np.asarray(value)
        # dtype=float alone would drop an imaginary part (with a warning) and parse strings.
        if raw.dtype.kind not in "biufO":
            raise TypeError(f"dtype {raw.dtype}")
        array = np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as e:
        kind = "complex " if np.iscomplexobj(value) else ""
        raise StateError(
            f"{name} must be a real number or an array of real numbers, got {kind}{value!r}. "
            "Pass floats (for a complex array, its .real if the imaginary part is meant to be 0)."
        ) from e
    if shape is not None and array.shape != shape:
        raise StateError(
            f"{name} must have shape {shape}, got shape {array.shape}: {array}. Pass one value "
            "per joint, in joint order."
        )
    if not np.all(np.isfinite(array)):
        raise StateError(f"{name} must be finite, got {array}. Check the caller for NaN or inf.")
    return array


def positive_time(value: object, name: str) -> float:
    """Return a duration or period [s], checking it is a finite positive number.

    Raises:
        ConfigurationError: ``value`` is not a finite number > 0.
    """
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not (math.isfinite(value) and value > 0.0)
    ):
        raise ConfigurationError(f"{name} must be a positive number [s], got {value!r}.")
    return float(value)


def whole_multiple(value: float, step: float, name: str, step_name: str) -> int:
    """How many ``step`` make ``value`` [s], checking that it is a whole number >= 1.

    Raises:
        ConfigurationError: ``value`` is not a whole multiple of ``step``.
    """
    count = round(value / step)
    if count < 1 or not math.isclose(count * step, value, rel_tol=1e-9):
        raise ConfigurationError(
            f"{name}={value} s must be a whole multiple of {step_name}={step} s; got "
            f"{value / step:.6g} steps."
        )
    return int(count)
