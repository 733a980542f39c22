"""End stops of the actuators' travel: a stiff, damped contact, never an exception."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


def end_stop_force(
    y: Vector, ydot: Vector, low: Vector, high: Vector, stiffness: Vector, damping: Vector
) -> Vector:
    """Force of the end stops on actuators at ``y`` moving at ``ydot`` [N or N m]. Shape (n,).

    A Kelvin-Voigt contact (spring ``stiffness``, damper ``damping``) while an actuator is past a
    stop, zero inside ``[low, high]``. The contact pushes and never pulls: the force is clipped at
    zero, so a rebounding actuator leaves the stop without sticking to it.
    """
    below = np.maximum(stiffness * (low - y) - damping * ydot, 0.0)
    above = np.minimum(stiffness * (high - y) - damping * ydot, 0.0)
    return np.where(y < low, below, np.where(y > high, above, 0.0))
