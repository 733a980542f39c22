"""Where a step crosses a kink of its right-hand side, and the steps that cross it instead.

A system whose rates are continuous but not smooth everywhere (the hydraulic bench's valves, port
valves, stops and friction, :mod:`~nnsmc_pin.plant.hydraulics.kinks`) names each kink as the zero
of a switching function. A step over which one changes sign is replaced: the first zero is
bracketed on the step's dense output (:func:`kink_bracket`), and the step becomes one to just
before it and a short one across it (:func:`kink_plan`), whose error falls with its length. A kink
the state slides along (:func:`sliding`) and kinks past :data:`KINK_MOST` in a period are left to
the error control. The kernel's twin is ``nnsmc/plant/kink_location.hpp``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


KINK_WINDOW = 1e-3
"""Twice the length of the step that crosses a kink of the right-hand side, as a fraction of the
step that found it (:func:`kink_plan`), and four times the bracket's width (:func:`kink_bracket`).
1 turns the location off, the error control alone (the bench's rule before issue 26)."""

KINK_RETRIES = 4
"""The most times the steps are planned again around one kink; the last try is accepted."""

KINK_MOST = 32
"""The most kinks located in one control period; past it, the error control alone until the next.

With :func:`sliding`, it bounds the cost of a state that chatters across a jump (a joint whose
Coulomb friction holds it: its velocity crosses zero in every step) to a few steps per kink."""


def sliding(lo: float, after_crossing: bool) -> bool:
    """Whether a kink found at the fraction ``lo`` of a step is one the state slides along.

    A kink at the step's start (``lo = 0``: within the bracket's width) right after a step that
    crossed one is the same kink met again: the state chatters across it (a Filippov sliding mode,
    as Coulomb friction holding a joint). Locating it again would cross it in ever shorter steps;
    the step is left to the error control instead.
    """
    return after_crossing and lo == 0.0


def kink_bracket(
    g0: Vector, g1: Vector, values_at: Callable[[float], Vector], window: float
) -> tuple[float, float] | None:
    """Where a step crosses its first kink, ``(lo, hi)`` as fractions of the step; None for none.

    ``g0`` and ``g1`` are the switching functions at the step's start and end, ``values_at(theta)``
    them at the fraction ``theta`` of the step (from its dense output). A function crosses when
    ``g0 g1 < 0`` (one that starts or ends at zero does not). The first fraction at which any has
    changed sign from ``g0`` is bracketed by bisection to ``hi - lo <= window / 4``. Each array
    shape (k,).
    """
    if not bool(np.any(g0 * g1 < 0.0)):
        return None
    lo, hi = 0.0, 1.0
    while hi - lo > 0.25 * window:
        middle = 0.5 * (lo + hi)
        if bool(np.any(g0 * values_at(middle) < 0.0)):
            hi = middle
        else:
            lo = middle
    return lo, hi


def kink_plan(h: float, lo: float, window: float) -> list[tuple[float, bool]]:
    """The steps ``(length [s], whether it crosses the kink)`` that replace a step ``h`` over a kink.

    One to ``lo h``, just before the kink (none when ``lo = 0``), then one of ``window h / 2``
    across it, at least twice the bracket's width: the rates' kink (or jump) then lies inside a
    step ``window`` times shorter, and its error with it.
    """
    across = (0.5 * window * h, True)
    return [(lo * h, False), across] if lo > 0.0 else [across]


def planned_fit(h: float, remaining: float) -> tuple[float, bool]:
    """A planned step ``h`` [s] with ``remaining`` [s] left to the instant; whether it ends there."""
    if h >= remaining * (1.0 - 1e-12):
        return remaining, True
    return h, False
