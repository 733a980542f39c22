"""The one step-size control of the error-controlled steps: the arm's DP45 and ROS2, and the bench.

A step of size ``h`` is accepted when the RMS over the controlled entries of
``error_i / (atol_i + rtol max(|y_i|, |y_new_i|))`` (:func:`error_norm`) is at most 1,
Hairer-Norsett-Wanner II.4. The next step is ``h min(max_factor, max(min_factor, safety
norm^exponent))``, with the exponent ``-1 / (order of the error estimate + 1)``, and at most ``h``
right after a rejection (:meth:`StepControl.accepted`). A step is shortened to end exactly at the
next instant, and split into two equal halves when it would otherwise leave a sliver shorter than
itself (:meth:`StepControl.fit`); a step so shortened does not shorten the one carried on. The
kernel's twin is ``StepControl`` in ``nnsmc/plant/integrators.hpp``, with its record
``StepControlSpec`` in ``nnsmc/plant/integrators_spec.hpp``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class StepControlSpec:
    """The kernel record of the step-size rule's factors (``integrators_spec.hpp``).

    Attributes:
        safety: Safety factor of the step-size update, in (0, 1).
        min_factor: Smallest step-size ratio between two steps, in (0, 1).
        max_factor: Largest step-size ratio between two steps, > 1.
    """

    safety: float = 0.9
    min_factor: float = 0.2
    max_factor: float = 10.0


class StepControl:
    """The step-size rule of an error estimate of order ``q`` (module docstring).

    Args:
        spec: The rule's factors.
        exponent: ``-1 / (q + 1)``.
        max_step: Largest step [s].
    """

    def __init__(self, spec: StepControlSpec, exponent: float, max_step: float = math.inf):
        self.spec, self.exponent, self.max_step = spec, exponent, max_step

    def __repr__(self) -> str:
        return f"StepControl({self.spec}, exponent={self.exponent}, max_step={self.max_step})"

    def first(self, carried: float | None, interval: float) -> float:
        """The first step to try: the carried one, or ``interval`` [s] before any, within max_step."""
        return min(carried or interval, self.max_step)

    @staticmethod
    def fit(h: float, remaining: float) -> tuple[float, bool]:
        """The step to try with ``remaining`` [s] left to the next instant; whether it ends there."""
        if h >= remaining * (1.0 - 1e-12):
            return remaining, True
        return (0.5 * remaining if h > 0.5 * remaining else h), False

    def accepted(self, h: float, wanted: float, norm: float, rejections: int) -> float:
        """The step after an accepted step ``h`` (``wanted`` before :meth:`fit`) of error ``norm``."""
        spec = self.spec
        factor = (
            spec.max_factor
            if norm == 0.0
            else min(spec.max_factor, max(spec.min_factor, spec.safety * norm**self.exponent))
        )
        if rejections:
            factor = min(factor, 1.0)
        # A step shortened to reach the instant says little about the step allowed.
        h_next = h * factor
        if h < wanted and factor >= 1.0:
            h_next = max(h_next, wanted)
        return min(h_next, self.max_step)

    def rejected(self, h: float, norm: float) -> float:
        """The step to try after rejecting ``h`` at error ``norm`` (NaN or inf: the smallest ratio)."""
        spec = self.spec
        if not math.isfinite(norm):
            return h * spec.min_factor
        return h * max(spec.min_factor, spec.safety * norm**self.exponent)


def error_norm(
    error: Vector, y: Vector, y_new: Vector, atol: Vector, rtol: float
) -> tuple[float, Vector]:
    """The RMS of the scaled error (NaN for a non-finite step) and the scaled error.

    Summed in entry order, as the kernel sums it. Each array shape (m,), ``atol`` per entry.
    """
    ratio = error / (atol + rtol * np.maximum(np.abs(y), np.abs(y_new)))
    squares = 0.0
    for value in ratio.tolist():
        squares += value * value
    return math.sqrt(squares / ratio.shape[0]), ratio
