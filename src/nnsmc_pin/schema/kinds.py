"""The kinds of value a key may hold: numbers, integers, strings, flags, choices, arrays.

A :class:`Kind` checks and converts one value and raises :class:`Invalid` with the reason; the
number rules are those of :func:`~nnsmc_pin.validation.check_scalar`, through
:func:`~nnsmc_pin.validation.scalar_problem`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from nnsmc_pin.schema.source import closest
from nnsmc_pin.validation import is_real, scalar_problem


class Invalid(Exception):
    """Raised by a :class:`Kind` check with the reason; :func:`validate` adds where it happened."""


@dataclass(frozen=True)
class Kind:
    """How a value is checked and converted.

    Attributes:
        describe: The expected type, as the documentation and the error messages say it.
        convert: ``value -> converted value``; raises :class:`Invalid` with the reason.
    """

    describe: str
    convert: Callable[[Any], Any]


def _is_number(value: Any) -> bool:
    return is_real(value)


def _float(value: Any) -> float:
    try:
        return float(value)
    except OverflowError:
        raise Invalid(f"must be a number of at most 1.8e308, got {value!r}") from None


def number(minimum: float | None = None, positive: bool = False, finite: bool = True) -> Kind:
    """A real number (a boolean is not one), optionally ``>= minimum`` or ``> 0``.

    The rules are :func:`~nnsmc_pin.validation.check_scalar`'s, which constructors apply.
    """

    def convert(value: Any) -> float:
        problem = scalar_problem(value, minimum=minimum, positive=positive, finite=finite)
        if problem is not None:
            raise Invalid(f"{problem.reason}, got {value!r}")
        return float(value)

    bound = " > 0" if positive else "" if minimum is None else f" >= {minimum:g}"
    return Kind(f"number{bound}", convert)


def integer(minimum: int | None = None, maximum: int | None = None) -> Kind:
    """A whole number (not a boolean, not a float) in ``[minimum, maximum]`` where given.

    The rules are :func:`~nnsmc_pin.validation.check_scalar`'s, which constructors apply.
    """

    def convert(value: Any) -> int:
        problem = scalar_problem(value, integer=True, minimum=minimum, maximum=maximum)
        if problem is not None:
            raise Invalid(f"{problem.reason}, got {value!r}")
        return int(value)

    bounds = [f">= {minimum}"] * (minimum is not None) + [f"<= {maximum}"] * (maximum is not None)
    return Kind(" ".join(["integer", *bounds]), convert)


def text() -> Kind:
    """A string."""

    def convert(value: Any) -> str:
        if not isinstance(value, str):
            raise Invalid(f"must be a string, got {value!r}")
        return value

    return Kind("string", convert)


def flag() -> Kind:
    """A boolean, ``true`` or ``false``."""

    def convert(value: Any) -> bool:
        if not isinstance(value, bool):
            raise Invalid(f"must be true or false, got {value!r}")
        return value

    return Kind("boolean", convert)


def choice(*options: str) -> Kind:
    """One of a few strings."""

    def convert(value: Any) -> str:
        if value not in options:
            hint = closest(value, options) if isinstance(value, str) else ""
            raise Invalid(f"must be one of {list(options)}, got {value!r}{hint}")
        return str(value)

    return Kind("one of " + ", ".join(f'"{option}"' for option in options), convert)


def array(
    ndim: int,
    minimum: float | None = None,
    positive: bool = False,
    scalar: bool = False,
    finite: bool = True,
    describe: str | None = None,
) -> Kind:
    """A list of numbers (``ndim`` 1) or a list of rows (``ndim`` 2) as a float array.

    Args:
        ndim: 1 or 2.
        minimum: Every entry ``>= minimum`` when given.
        positive: Every entry ``> 0``.
        scalar: Also accept one number (a 0-d array, broadcast by the caller).
        finite: Entries must be finite (``inf`` allowed when False; NaN never is).
        describe: Documentation of the type; generated when None.
    """

    def convert(value: Any) -> np.ndarray:
        if scalar and _is_number(value):
            values = np.asarray(_float(value))
        else:
            values = _nested_numbers(value, ndim)
            if values.size == 0:
                raise Invalid(f"must not be empty, got {value!r}")
        if np.isnan(values).any() or (finite and not np.isfinite(values).all()):
            raise Invalid(f"must be finite, got {value!r}")
        if positive and not (values > 0.0).all():
            raise Invalid(f"entries must be > 0, got {value!r}")
        if minimum is not None and not (values >= minimum).all():
            raise Invalid(f"entries must be >= {minimum:g}, got {value!r}")
        return values

    if describe is None:
        describe = "list of numbers" if ndim == 1 else "list of lists of numbers"
        if scalar:
            describe = f"number or {describe}"
    return Kind(describe, convert)


def _nested_numbers(value: Any, ndim: int) -> np.ndarray:
    shape = "a list of numbers" if ndim == 1 else "a list of equally long lists of numbers"
    if ndim == 1:
        if not isinstance(value, list) or not all(_is_number(x) for x in value):
            raise Invalid(f"must be {shape}, got {value!r}")
        return np.array([_float(x) for x in value], dtype=float)
    if not isinstance(value, list) or not all(isinstance(row, list) for row in value):
        raise Invalid(f"must be {shape}, got {value!r}")
    rows = [_nested_numbers(row, 1) for row in value]
    if not rows or not rows[0].size:
        raise Invalid(f"must not be empty, got {value!r}")
    if len({row.shape for row in rows}) > 1:
        raise Invalid(f"must be {shape} (rows of one length), got {value!r}")
    return np.array(rows, dtype=float).reshape(len(rows), -1)
