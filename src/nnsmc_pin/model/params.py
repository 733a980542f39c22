"""Physical parameters of the paper's 3-DOF manipulator (Table 1).

The geometry and the mass distribution are not drawn in the paper's text; they follow from the
expressions printed in Appendix A:

* ``g1 = 0`` and ``m11`` depends on ``q2, q3`` only: joint 1 turns about the vertical axis, and
  ``m12 = m13 = 0`` says no mass sits off the arm plane.
* ``m11 = m3 l3^2 s23^2 + 2 m3 l2 l3 s2 s23 + (m2 + m3) l2^2 s2^2`` is ``sum m r^2`` for point masses
  at horizontal distances ``r2 = l2 sin q2`` and ``r3 = l2 sin q2 + l3 sin(q2 + q3)`` from that axis:
  joints 2 and 3 turn about parallel horizontal axes, ``m2`` sits at the distal end of link 2 and
  ``m3`` at the distal end of link 3, and neither link has rotational inertia of its own.
* ``g2 = -m3 g l3 s23 - (m2 + m3) g l2 s2`` is ``dV/dq2`` for ``V = g[(m2 + m3) l2 cos q2 +
  m3 l3 cos(q2 + q3)]``: the angles are measured from the upward vertical, so ``q = 0`` is the arm
  pointing straight up.
* ``m1`` and ``l1`` appear nowhere: link 1 is a vertical column of height ``l1`` whose mass lies on the
  joint-1 axis, where it adds neither inertia about that axis nor gravity torque.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.cylinder import HydraulicCylinder
from nnsmc_pin.validation import check_scalar

STANDARD_GRAVITY = 9.81
"""Gravitational acceleration [m/s^2]. The paper does not state its value; Pinocchio's default."""


@dataclass(frozen=True)
class ManipulatorParams:
    """Masses, lengths and cylinder hinge geometry of the 3-DOF manipulator.

    Defaults are the paper's Table 1.

    Attributes:
        m1: Mass of link 1 [kg], on the joint-1 axis.
        m2: Point mass at the distal end of link 2 [kg].
        m3: Point mass at the distal end of link 3 [kg].
        l1: Height of joint 2 above joint 1 [m].
        l2: Length of link 2, joint 2 to joint 3 [m].
        l3: Length of link 3, joint 3 to the end effector [m].
        d0: Length of the joint-3 cylinder at full retraction [m], eq. (3).
        d1: Distance from joint 3 to the cylinder's hinge on link 2 [m], eq. (3).
        d2: Distance from joint 3 to the cylinder's hinge on link 3 [m], eq. (3).
        gravity: Gravitational acceleration [m/s^2].
    """

    m1: float = 5.0
    m2: float = 5.0
    m3: float = 5.0
    l1: float = 0.1
    l2: float = 0.5
    l3: float = 0.2
    d0: float = 0.2453
    d1: float = 0.2471
    d2: float = 0.036
    gravity: float = STANDARD_GRAVITY

    def __post_init__(self) -> None:
        for field in fields(self):
            check_scalar(
                getattr(self, field.name),
                f"ManipulatorParams.{field.name}",
                positive=True,
                what="a finite positive number",
                hint="Give it in SI units ([kg], [m], [m/s^2]).",
            )
        if self.d1 >= self.l2:
            raise ConfigurationError(
                f"The cylinder hinge on link 2 (d1={self.d1}) must lie on link 2 (l2={self.l2}): "
                "choose d1 < l2."
            )
        if self.d2 >= self.l3:
            raise ConfigurationError(
                f"The cylinder hinge on link 3 (d2={self.d2}) must lie on link 3 (l3={self.l3}): "
                "choose d2 < l3."
            )
        HydraulicCylinder(self.d0, self.d1, self.d2)  # checks that the cylinder has a stroke
