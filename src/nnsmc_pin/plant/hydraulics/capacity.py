"""The torque each hydraulic actuator can deliver at a joint angle: its capacity.

With chamber a at supply and b at tank the piston force is largest, ``F_max = A_a p_s - A_b p_t``;
the other way round it is ``F_min = A_a p_t - A_b p_s`` (Merritt 1967: the stall forces). Eq. (5)
maps force to torque through the actuator's Jacobian ``J = dy/dq``, so the joint's capacity at
``q`` is the interval between ``J F_min`` and ``J F_max`` (``J = 1`` and ``A_a = A_b = D`` for a
rotary drive; the signed ``J_a3`` of eq. 4 for the cylinder, which swaps the ends). The end stops'
contact force is not counted: it is the structure's, not the actuator's.

:class:`TorqueCapacity` holds only what that needs (pressures, areas, the cylinder's hinges), so a
run's metadata records it (:meth:`TorqueCapacity.as_metadata`) and the metrics rebuild it from a
saved result (:meth:`TorqueCapacity.from_metadata`) without the plant.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError

Array = NDArray[np.float64]


@dataclass(frozen=True)
class TorqueCapacity:
    """The stall torques of a bench's actuators as functions of the joint angles.

    Attributes:
        supply_pressure: ``p_s`` [Pa] gauge.
        tank_pressure: ``p_t`` [Pa] gauge.
        area_a: ``A_a`` per joint, [m^3/rad] rotary or [m^2] cylinder. Shape (n,).
        area_b: ``A_b`` per joint, same units. Shape (n,).
        cylinder_joint: The joint driven by the cylinder (0-based), or None.
        hinges: The cylinder's Table 1 ``(d0, d1, d2)`` [m] and ``q3_max`` [rad], or None.
    """

    supply_pressure: float
    tank_pressure: float
    area_a: Array
    area_b: Array
    cylinder_joint: int | None = None
    hinges: tuple[float, float, float, float] | None = None

    def jacobian(self, q: ArrayLike) -> Array:
        """``dy/dq`` per joint [- or m/rad] at joint angles ``q`` [rad]. Shape as ``q``, (T, n).

        The cylinder's as :meth:`CylinderActuator.kinematics`, clipped to its one-to-one range.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        jacobian = np.ones_like(q)
        if self.cylinder_joint is not None and self.hinges is not None:
            _, d1, d2, q3_max = self.hinges
            q3 = np.clip(q[:, self.cylinder_joint], 0.0, q3_max)
            length = np.sqrt(d1 * d1 + d2 * d2 + 2.0 * d1 * d2 * np.cos(q3))
            jacobian[:, self.cylinder_joint] = -d1 * d2 * np.sin(q3) / length  # eq. (4), signed
        return jacobian

    def bounds(self, q: ArrayLike) -> tuple[Array, Array]:
        """``(lowest, highest)`` joint torque [N m] the actuators can deliver at ``q`` [rad].

        Args:
            q: Joint angles [rad], shape (T, n) or (n,).

        Returns:
            Two arrays of shape (T, n).
        """
        jacobian = self.jacobian(q)
        ps, pt = self.supply_pressure, self.tank_pressure
        extending = jacobian * (self.area_a * ps - self.area_b * pt)
        retracting = jacobian * (self.area_a * pt - self.area_b * ps)
        return np.minimum(extending, retracting), np.maximum(extending, retracting)

    def as_metadata(self) -> dict[str, Any]:
        """JSON-ready fields, for a result's metadata."""
        return {
            "supply_pressure": self.supply_pressure,
            "tank_pressure": self.tank_pressure,
            "area_a": self.area_a.tolist(),
            "area_b": self.area_b.tolist(),
            "cylinder_joint": self.cylinder_joint,
            "hinges": None if self.hinges is None else list(self.hinges),
        }

    @classmethod
    def from_metadata(cls, fields: dict[str, Any]) -> TorqueCapacity:
        """The capacity :meth:`as_metadata` recorded.

        Raises:
            ConfigurationError: A field is missing.
        """
        try:
            hinges = fields["hinges"]
            return cls(
                float(fields["supply_pressure"]),
                float(fields["tank_pressure"]),
                np.asarray(fields["area_a"], dtype=float),
                np.asarray(fields["area_b"], dtype=float),
                fields["cylinder_joint"],
                None if hinges is None else (hinges[0], hinges[1], hinges[2], hinges[3]),
            )
        except (KeyError, TypeError, IndexError) as e:
            raise ConfigurationError(
                f"A result's torque capacity needs the fields of TorqueCapacity.as_metadata, got "
                f"{fields!r} ({e!r}); re-run it to record them."
            ) from e
