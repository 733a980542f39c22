"""The hydraulic cylinder that drives joint 3, eq. (3)-(6).

The cylinder is hinged on link 2 at distance ``d1`` from joint 3 and on link 3 at distance ``d2``. The
hinges and joint 3 form a triangle whose angle at joint 3 is ``pi - q3``, so the cylinder length is
(eq. 3)::

    d0 + d3 = sqrt(d1^2 + d2^2 - 2 d1 d2 cos(pi - q3))

with ``d3`` the piston position, zero at full retraction and positive when extending.

Sign convention. Differentiating eq. (3) gives ``dd3/dq3 = -d1 d2 sin(pi - q3) / (d0 + d3)``, which is
negative on the stroke: opening the elbow (``q3`` up) retracts the piston. The paper's eq. (4) prints
the same expression without the minus sign, i.e. its magnitude. :meth:`HydraulicCylinder.jacobian`
returns the signed derivative, so that eq. (5) ``tau3 = J_a3^T F3`` gives a negative joint torque for a
positive (extending) force.

Stroke. ``d3 >= 0`` (``d0`` is the fully retracted length) and the longest the cylinder can be is
``d1 + d2`` at ``q3 = 0``. Hence ``q3`` lies in ``[0, q3_max]`` with ``cos(pi - q3_max) = (d1^2 + d2^2 -
d0^2) / (2 d1 d2)``; for Table 1 ``q3_max = 97.05 deg`` and the stroke is ``[0, 37.8 mm]``. The map is
one-to-one there and not beyond (``q3 < 0`` folds back onto ``q3 > 0``), so angles outside it raise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ActuatorRangeError, ConfigurationError
from nnsmc_pin.validation import check_scalar, finite_array


class HingeGeometry(Protocol):
    """Anything that carries the cylinder's three lengths of eq. (3) [m], e.g. ``ManipulatorParams``."""

    @property
    def d0(self) -> float:
        """Fully retracted length [m]."""
        ...

    @property
    def d1(self) -> float:
        """Hinge distance from joint 3 on link 2 [m]."""
        ...

    @property
    def d2(self) -> float:
        """Hinge distance from joint 3 on link 3 [m]."""
        ...


_RANGE_TOLERANCE = 1e-12


@dataclass(frozen=True)
class HydraulicCylinder:
    """Kinematics of the joint-3 cylinder, eq. (3)-(6).

    Attributes:
        d0: Fully retracted length [m].
        d1: Hinge distance from joint 3 on link 2 [m].
        d2: Hinge distance from joint 3 on link 3 [m].
    """

    d0: float
    d1: float
    d2: float

    def __post_init__(self) -> None:
        for name in ("d0", "d1", "d2"):
            check_scalar(
                getattr(self, name),
                f"HydraulicCylinder.{name}",
                positive=True,
                unit="m",
                what="a finite positive length",
            )
        if not abs(self.d1 - self.d2) < self.d0 < self.d1 + self.d2:
            raise ConfigurationError(
                f"The retracted cylinder length d0={self.d0} must lie between |d1 - d2|="
                f"{abs(self.d1 - self.d2):.6g} and d1 + d2={self.d1 + self.d2:.6g}, or the cylinder "
                "has no stroke."
            )

    @classmethod
    def from_params(cls, params: HingeGeometry) -> HydraulicCylinder:
        """Build the cylinder of a manipulator's parameters, e.g. a ``ManipulatorParams``."""
        return cls(params.d0, params.d1, params.d2)

    @property
    def q3_max(self) -> float:
        """Joint angle at full retraction [rad]; the stroke is ``q3`` in ``[0, q3_max]``."""
        cos_included = (self.d1**2 + self.d2**2 - self.d0**2) / (2.0 * self.d1 * self.d2)
        return math.pi - math.acos(cos_included)

    @property
    def stroke(self) -> float:
        """Piston travel from full retraction to full extension [m]."""
        return self.d1 + self.d2 - self.d0

    def length(self, q3: ArrayLike) -> NDArray[np.float64]:
        """Hinge-to-hinge length ``d0 + d3`` [m], eq. (3)."""
        q3 = self._check_angle(q3)
        return np.sqrt(self.d1**2 + self.d2**2 - 2.0 * self.d1 * self.d2 * np.cos(np.pi - q3))

    def position(self, q3: ArrayLike) -> NDArray[np.float64]:
        """Piston position ``d3`` [m] for joint angle ``q3`` [rad], eq. (3)."""
        return self.length(q3) - self.d0

    def jacobian(self, q3: ArrayLike) -> NDArray[np.float64]:
        """Signed ``J_a3 = dd3/dq3`` [m/rad], eq. (4) with the sign the paper drops."""
        q3 = self._check_angle(q3)
        return -self.d1 * self.d2 * np.sin(np.pi - q3) / self.length(q3)

    def joint_torque(self, q3: ArrayLike, force: ArrayLike) -> NDArray[np.float64]:
        """Joint-3 torque [N m] from the cylinder force ``F3`` [N], eq. (5)."""
        return self.jacobian(q3) * finite_array(force, "force")

    def actuator_velocity(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        """Actuator-space velocity ``(dq1, dq2, dd3)`` for joint velocity ``v``, eq. (6).

        Args:
            q: Joint configuration [rad]. Shape (3,).
            v: Joint velocity [rad/s]. Shape (3,).

        Returns:
            ``(dq1 [rad/s], dq2 [rad/s], dd3 [m/s])``. Shape (3,).
        """
        q = finite_array(q, "q", (3,))
        v = finite_array(v, "v", (3,))
        return np.diag([1.0, 1.0, float(self.jacobian(q[2]))]) @ v

    def joint_angle(self, d3: ArrayLike) -> NDArray[np.float64]:
        """Inverse of eq. (3): the joint angle ``q3`` [rad] for piston position ``d3`` [m]."""
        d3 = finite_array(d3, "d3")
        if np.any(d3 < -_RANGE_TOLERANCE) or np.any(d3 > self.stroke + _RANGE_TOLERANCE):
            raise ActuatorRangeError(
                f"Piston position d3={d3} m lies outside the stroke [0, {self.stroke:.6g}] m. "
                "d3 is measured from full retraction; pass a value inside the stroke."
            )
        cos_included = (self.d1**2 + self.d2**2 - (self.d0 + d3) ** 2) / (2.0 * self.d1 * self.d2)
        return np.pi - np.arccos(np.clip(cos_included, -1.0, 1.0))

    def _check_angle(self, q3: ArrayLike) -> NDArray[np.float64]:
        q3 = finite_array(q3, "q3")
        if np.any(q3 < -_RANGE_TOLERANCE) or np.any(q3 > self.q3_max + _RANGE_TOLERANCE):
            raise ActuatorRangeError(
                f"Joint angle q3={q3} rad lies outside the cylinder's range [0, {self.q3_max:.6g}] "
                f"rad ([0, {math.degrees(self.q3_max):.4g}] deg). Angles are in radians; convert "
                "degrees with numpy.deg2rad."
            )
        return q3
