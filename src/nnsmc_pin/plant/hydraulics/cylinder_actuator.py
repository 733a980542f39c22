"""The joint-3 cylinder as an actuator: eq. (3)-(6) with chambers and end stops.

The piston position ``y = d3`` and velocity ``y' = J_a3 q3'`` come from the existing
:class:`~nnsmc_pin.model.cylinder.HydraulicCylinder` (eq. 3-4, with the signed Jacobian, negative on
the stroke: opening the elbow retracts the piston). The piston force ``F = p_a A_a - p_b A_b``
(bore side a, rod side b, positive extending) becomes the joint torque ``tau_3 = J_a3 F`` by eq.
(5). Chamber volumes ``V_a = V_0 + A_a y`` and ``V_b = V_0 + A_b (stroke - y)``.

End stops sit ``stop_margin`` inside the geometric stroke ``[0, d1 + d2 - d0]``: at ``y = stroke``
(``q3 = 0``) the Jacobian vanishes, so a stop there could not hold the joint. Beyond the
cylinder's one-to-one range ``[0, q3_max]`` the kinematics is evaluated at the nearest end (the
stops keep the joint away from it; the clip only keeps a diverging run evaluable until the
divergence check stops it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.cylinder import HydraulicCylinder
from nnsmc_pin.plant.hydraulics.parameters import ActuatorParameters


@dataclass(frozen=True)
class CylinderSpec:
    """The kernel record of the cylinder's geometry (``cylinder_actuator.hpp``).

    Table 1's d0, d1, d2 [m] and the end of the one-to-one range q3_max [rad].
    """

    d0: float
    d1: float
    d2: float
    q3_max: float


@dataclass(frozen=True)
class CylinderActuator:
    """The differential cylinder on joint 3.

    Attributes:
        parameters: Bore, rod, volumes, leakage and stops.
        cylinder: The kinematics of eq. (3)-(6), from Table 1.
    """

    parameters: ActuatorParameters
    cylinder: HydraulicCylinder

    def kernel_spec(self) -> CylinderSpec:
        """What the kernel's ``cylinder_actuator.hpp`` reads (:mod:`nnsmc_pin.boundary`)."""
        c = self.cylinder
        return CylinderSpec(d0=c.d0, d1=c.d1, d2=c.d2, q3_max=c.q3_max)

    def __post_init__(self) -> None:
        margin = self.parameters.stop_margin
        if not 2.0 * margin < self.cylinder.stroke:
            raise ConfigurationError(
                f"stop_margin = {margin} m leaves no stroke of the {self.cylinder.stroke:.4g} m "
                "the cylinder has; use a smaller margin."
            )

    @property
    def travel(self) -> tuple[float, float]:
        """The geometric stroke ``(0, stroke)`` [m]."""
        return 0.0, self.cylinder.stroke

    @property
    def stops(self) -> tuple[float, float]:
        """Piston positions of the end stops [m]."""
        margin = self.parameters.stop_margin
        return margin, self.cylinder.stroke - margin

    def kinematics(self, q3: float) -> tuple[float, float]:
        """``(d3, J_a3)``: piston position [m] and signed Jacobian [m/rad], eq. (3)-(4)."""
        cyl = self.cylinder
        q3 = min(max(q3, 0.0), cyl.q3_max)
        # eq. (3) and the signed eq. (4), inline: this runs at every integrator stage
        length = math.sqrt(cyl.d1 * cyl.d1 + cyl.d2 * cyl.d2 + 2.0 * cyl.d1 * cyl.d2 * math.cos(q3))
        return length - cyl.d0, -cyl.d1 * cyl.d2 * math.sin(q3) / length
