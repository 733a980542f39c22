"""Rotary actuators on joints 1 and 2: torque ``D (p_a - p_b)``, flow ``D q'``.

A rotary drive (vane or rack-and-pinion) of displacement ``D`` [m^3/rad] on the joint axis: its
actuator coordinate is the joint angle itself (eq. 6, the identity rows), its chamber volumes are
``V_a = V_0 + D (q - q_lo)`` and ``V_b = V_0 + D (q_hi - q)`` over the travel ``[q_lo, q_hi]``,
which is the URDF joint range (the single source of the arm's geometry). End stops at the ends of
the travel are a stiff, damped contact
(:func:`~nnsmc_pin.plant.hydraulics.end_stop.end_stop_force`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plant.hydraulics.parameters import ActuatorParameters


@dataclass(frozen=True)
class RotaryActuator:
    """A rotary drive on one joint.

    Attributes:
        parameters: Displacement, volumes, leakage and stops.
        travel: ``(q_lo, q_hi)`` [rad], the joint range.
    """

    parameters: ActuatorParameters
    travel: tuple[float, float]

    def __post_init__(self) -> None:
        low, high = self.travel
        if not (np.isfinite(low) and np.isfinite(high) and low < high):
            raise ConfigurationError(
                f"A rotary actuator needs a finite joint range [q_lo, q_hi] with q_lo < q_hi [rad] "
                f"(the URDF limits), got {self.travel}. Give the joint finite limits."
            )

    @property
    def stops(self) -> tuple[float, float]:
        """Actuator positions of the end stops [rad]: the ends of the travel."""
        return self.travel

    def kinematics(self, q: float) -> tuple[float, float]:
        """``(y, J)``: actuator position [rad] and ``dy/dq`` [-] (1) at joint angle ``q`` [rad]."""
        return q, 1.0
