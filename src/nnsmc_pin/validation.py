"""Checks of user-supplied numbers and arrays, shared by every layer.

:func:`check_scalar` is the one check of a scalar parameter (a gain, a count, a length, a bound):
a boolean is never a number, NaN never passes, infinity only where asked for, and the range is
stated once. The schema's ``number`` and ``integer`` kinds (:mod:`nnsmc_pin.schema`) apply the same
rules through :func:`scalar_problem`, so a scenario file and a constructor accept the same values.
"""

from __future__ import annotations

import math
from typing import Literal, NamedTuple, cast, overload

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


class ScalarProblem(NamedTuple):
    """Why a value is not an admissible scalar.

    Attributes:
        reason: What the value must be, e.g. ``"must be an integer >= 1"`` or ``"must be > 0"``.
        hint: How to fix it.
    """

    reason: str
    hint: str


def is_real(value: object) -> bool:
    """Whether ``value`` is a real number: an int or float (NumPy's too), never a boolean."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def _bounds(
    minimum: float | None,
    maximum: float | None,
    below: float | None,
    positive: bool,
    nonzero: bool,
    above: float | None = None,
) -> str:
    """The range as the messages write it: ``" > 0"``, ``" >= 1 and <= 9"``, ``" in [0, 3)"``."""
    if below is not None and minimum is not None:
        return f" in [{minimum:g}, {below:g})"  # an index
    if above is not None and maximum is not None:
        return f" in ({above:g}, {maximum:g}]"
    low = " > 0" if positive else "" if minimum is None else f" >= {minimum:g}"
    low = f" > {above:g}" if above is not None else low
    high = "" if maximum is None else f" <= {maximum:g}"
    high += "" if below is None else f" < {below:g}"
    if low and high:
        return f"{low} and{high}"
    return low or high or (" other than 0" if nonzero else "")


def scalar_problem(
    value: object,
    *,
    integer: bool = False,
    minimum: float | None = None,
    maximum: float | None = None,
    below: float | None = None,
    above: float | None = None,
    positive: bool = False,
    nonzero: bool = False,
    finite: bool = True,
) -> ScalarProblem | None:
    """Why ``value`` is not an admissible scalar, or None when it is. See :func:`check_scalar`."""
    bounds = _bounds(minimum, maximum, below, positive, nonzero, above)
    kind = "an integer" if integer else "a number"
    if isinstance(value, (bool, np.bool_)):
        return ScalarProblem(
            f"must be {kind}{bounds}", f"{value!r} is a boolean, not a number: write the number."
        )
    if integer and not isinstance(value, (int, np.integer)):
        return ScalarProblem(f"must be {kind}{bounds}", "Pass a whole number as an int (2, not 2.0).")
    if not is_real(value):
        return ScalarProblem(
            f"must be {kind}{bounds}", f"Pass an int or a float, not a {type(value).__name__}."
        )
    try:
        number = float(value)  # type: ignore[arg-type]
    except OverflowError:
        return ScalarProblem("must be a number of at most 1.8e308", "Pass a smaller number.")
    if finite and not math.isfinite(number):
        return ScalarProblem(
            f"must be a finite number{bounds}", "Check how the value was computed (NaN or inf)."
        )
    if math.isnan(number):
        return ScalarProblem(f"must be {kind}{bounds}, not NaN", "Check how the value was computed.")
    inside = (
        (not positive or number > 0.0)
        and (minimum is None or number >= minimum)
        and (maximum is None or number <= maximum)
        and (below is None or number < below)
        and (above is None or number > above)
        and (not nonzero or number != 0.0)
    )
    if not inside:
        reason = f"must be {kind}{bounds}" if integer else f"must be{bounds}"
        return ScalarProblem(reason, f"Choose a value{bounds}.")
    return None


@overload
def check_scalar(
    value: object,
    name: str,
    *,
    integer: Literal[True],
    minimum: float | None = None,
    maximum: float | None = None,
    below: float | None = None,
    above: float | None = None,
    positive: bool = False,
    nonzero: bool = False,
    finite: bool = True,
    unit: str = "",
    what: str = "",
    alternative: str = "",
    hint: str = "",
) -> int: ...


@overload
def check_scalar(
    value: object,
    name: str,
    *,
    integer: Literal[False] = False,
    minimum: float | None = None,
    maximum: float | None = None,
    below: float | None = None,
    above: float | None = None,
    positive: bool = False,
    nonzero: bool = False,
    finite: bool = True,
    unit: str = "",
    what: str = "",
    alternative: str = "",
    hint: str = "",
) -> float: ...


def check_scalar(
    value: object,
    name: str,
    *,
    integer: bool = False,
    minimum: float | None = None,
    maximum: float | None = None,
    below: float | None = None,
    above: float | None = None,
    positive: bool = False,
    nonzero: bool = False,
    finite: bool = True,
    unit: str = "",
    what: str = "",
    alternative: str = "",
    hint: str = "",
) -> float:
    """Return ``value`` as a float (an int when ``integer``), checking that it is an admissible scalar.

    The one check of a scalar parameter. A boolean is never a number (``True`` is not 1 here), NaN
    never passes, and infinity only with ``finite=False``.

    Args:
        value: The value to check.
        name: How the message names it, e.g. ``"HydraulicCylinder.d0"`` or ``"grid.mass_scale"``.
        integer: Require an int (a NumPy integer too; a float such as 2.0 is refused).
        minimum: Smallest admissible value, when given.
        maximum: Largest admissible value, when given.
        below: Strict upper bound, when given (``joint`` below ``nv``).
        above: Strict lower bound, when given (a factor above 1).
        positive: Require ``value > 0``.
        nonzero: Require ``value != 0``.
        finite: Refuse infinity (NaN is always refused).
        unit: SI unit for the message, e.g. ``"s"``.
        what: What the value must be in the caller's words, e.g. ``"a positive length"``; by
            default the message states the failed rule (``"must be > 0"``).
        alternative: What else is accepted and handled by the caller, e.g. ``"or None for all
            cores"``; it follows the requirement in the message.
        hint: How to fix the value in the caller's terms; follows the generic hint of the failed
            check.

    Raises:
        ConfigurationError: The value is a boolean, not a number, not finite, or out of range. The
            message names the value, says what it must be and how to fix it.
    """
    problem = scalar_problem(
        value,
        integer=integer,
        minimum=minimum,
        maximum=maximum,
        below=below,
        above=above,
        positive=positive,
        nonzero=nonzero,
        finite=finite,
    )
    if problem is not None:
        requirement = (f"must be {what}" if what else problem.reason) + (f" [{unit}]" if unit else "")
        requirement += f", {alternative}" if alternative else ""
        advice = f"{problem.hint} {hint}" if hint else problem.hint
        raise ConfigurationError(f"{name} {requirement}, got {value!r}. {advice}")
    real = cast(float, value)  # an int, a float or a NumPy number: checked above
    return int(real) if integer else float(real)


def positive_time(value: object, name: str) -> float:
    """Return a duration or period [s], checking it is a finite positive number.

    Raises:
        ConfigurationError: ``value`` is not a finite number > 0.
    """
    return check_scalar(value, name, positive=True, unit="s", what="a positive number")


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


def numpy_read_reason(error: BaseException) -> str:
    """Why numpy could not read a file, without its advice to load pickles (which could run code)."""
    if "pickle" in str(error):
        return "it holds Python objects (pickled or dtype object), not numbers"
    return f"{type(error).__name__}: {error}"
