"""Joint-space PD control, eq. (7), with and without gravity compensation (Table 2 gains)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import Controller, gain_vector
from nnsmc_pin.controllers.computed_torque import ComputedTorque, require_vector_space
from nnsmc_pin.controllers.table2 import TABLE2_KD, TABLE2_KP, table2_gain
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.trajectory import ReferenceSample

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class PDSpec:
    """The kernel record of PD and PD+G (``pd.hpp``): gains [N m/rad], [N m s/rad], shape (nv,)."""

    kp: Vector
    kd: Vector
    gravity: bool


class PDController(Controller):
    """Plain PD: ``tau = -Kp e - Kd e'`` with ``e = q - q_d``, eq. (7).

    No model at all, so gravity is fought by the proportional term alone and leaves a steady-state
    error. This is the "PD" of the paper's comparison (the paper gives no gravity term for it).

    Args:
        robot: Nominal model (only its size is used).
        dt: Control period [s].
        kp: Proportional gain [N m/rad], > 0. Shape () or (nv,). Default Table 2.
        kd: Derivative gain [N m s/rad], >= 0. Shape () or (nv,). Default Table 2.
    """

    name = "pd"
    torque_jumps = False  # no state: the torque is continuous across the instants
    gain_bounds = {"kp": "> 0", "kd": ">= 0"}

    def __init__(
        self,
        robot: RobotModel,
        dt: float,
        kp: ArrayLike | None = None,
        kd: ArrayLike | None = None,
    ):
        super().__init__(robot, dt)
        require_vector_space(robot)
        n = robot.nv
        self.kp = gain_vector(table2_gain(kp, TABLE2_KP, "kp", n), "kp", n)
        self.kd = gain_vector(table2_gain(kd, TABLE2_KD, "kd", n), "kd", n, allow_zero=True)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(kp={self.kp.tolist()}, kd={self.kd.tolist()}, dt={self.dt})"

    def torque(self, t: float, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """PD torque [N m], eq. (7). Shape (nv,)."""
        return self.kp * (ref.q - q) + self.kd * (ref.v - v)

    def kernel_spec(self) -> PDSpec:
        """What the kernel's ``pd.hpp`` runs (:mod:`nnsmc_pin.boundary`)."""
        return PDSpec(kp=self.kp, kd=self.kd, gravity=False)


class PDGravityController(PDController):
    """PD plus gravity compensation from the nominal model: ``tau = G^(q) - Kp e - Kd e'``.

    Same arguments as :class:`PDController`. Reported as ``pdg`` next to the plain ``pd``.
    """

    name = "pdg"

    def __init__(
        self,
        robot: RobotModel,
        dt: float,
        kp: ArrayLike | None = None,
        kd: ArrayLike | None = None,
    ):
        super().__init__(robot, dt, kp, kd)
        self._dynamics = ComputedTorque(robot)

    def torque(self, t: float, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """PD torque plus ``G^(q)`` [N m]. Shape (nv,)."""
        tau = self._dynamics.gravity(q)
        tau += self.kp * (ref.q - q)
        tau += self.kd * (ref.v - v)
        return tau

    def kernel_spec(self) -> PDSpec:
        """What the kernel's ``pd.hpp`` runs, gravity compensation on."""
        return PDSpec(kp=self.kp, kd=self.kd, gravity=True)
