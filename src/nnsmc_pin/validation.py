"""Checks of user-supplied arrays, shared by every layer."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import StateError


def finite_array(
    value: ArrayLike, name: str, shape: tuple[int, ...] | None = None
) -> NDArray[np.float64]:
    """Return ``value`` as a float array, checking that it is finite and has ``shape``.

    Args:
        value: A number or array-like.
        name: Name used in the error message, e.g. ``"q"``.
        shape: Required shape, or None for any shape.

    Raises:
        StateError: The value is not numeric, not finite, or of the wrong shape.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise StateError(f"{name} must be a number or an array of numbers, got {value!r}.") from e
    if shape is not None and array.shape != shape:
        raise StateError(
            f"{name} must have shape {shape}, got shape {array.shape}: {array}. Pass one value "
            "per joint, in joint order."
        )
    if not np.all(np.isfinite(array)):
        raise StateError(f"{name} must be finite, got {array}. Check the caller for NaN or inf.")
    return array
