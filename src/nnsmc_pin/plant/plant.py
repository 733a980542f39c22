"""The true plant: the URDF robot plus a payload schedule and joint friction, eq. (1).

The plant is what the robot really is. It differs from the controller's nominal model (eq. 2) in
three ways that the controller does not know about:

* a payload at the end effector, a point mass or a rigid body, whose mass follows a profile in
  time: steps or ramps (:class:`~nnsmc_pin.plant.payload.PayloadSchedule`);
* actuator limits on the commanded torque (:class:`~nnsmc_pin.plant.actuators.ActuatorLimits`);
* joint friction ``tau_f = f1 qdot + f2 sign(qdot)`` (Table 2, "Disturbance"; the ``F_d qdot +
  F_s(qdot)`` of eq. 1), which Pinocchio's ``aba`` ignores, so the plant subtracts it itself.

Forward dynamics is ``qddot = M(q)^-1 (tau - tau_f - C(q, qdot) qdot - G(q))``, computed by ``pin.aba``
on the model carrying the current payload mass.

Coulomb friction uses ``sign(0) = 0`` (``numpy.sign``) and no smoothing: the discontinuity at zero
velocity is not located by the fixed-step integrator, so a step across a velocity reversal sees a
one-sided friction torque at each Runge-Kutta stage. The resulting error is of order
``h f2 / M_ii`` in velocity per crossing: about 5e-6 rad/s for joints 2 and 3 at h = 1 ms, and
3.6e-3 rad/s for joint 1 in the near-vertical pose where M_11 is 5.5e-4 kg m^2, that is a position
error of a few microradians, far below the tracking errors studied here. Without a stiction model,
a joint whose velocity stays near zero dithers within that band instead of sticking.

Payload changes happen at control instants and keep the joint velocities continuous: a step is a
payload caught by an impulse at the switching time, as in the paper's step profile (Figure 5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.boundary import kernel_spec_of
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import PayloadAttachment, RobotModel
from nnsmc_pin.plant.actuators import ActuatorLimits, ActuatorSpec
from nnsmc_pin.plant.friction import JointFriction
from nnsmc_pin.plant.payload import PayloadChanges, PayloadSchedule
from nnsmc_pin.plant.runge_kutta import rk4_step
from nnsmc_pin.validation import finite_array

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class PlantSpec:
    """The kernel record of the plant (``plant.hpp``).

    The payload-free robot, where its payload sits, the payload's changes, the friction and the actuator
    limits.
    """

    robot: RobotModel
    attachment: PayloadAttachment
    changes: PayloadChanges
    friction: JointFriction
    actuators: ActuatorSpec


class Plant:
    """The simulated robot: URDF model, payload profile, joint friction and actuator limits.

    The plant owns one copy of the robot's model whose payload-carrying body is reloaded by
    :meth:`load_payload` when the payload mass changes (the engines do it at the control periods
    :meth:`PayloadSchedule.changes` gives), so a payload ramp costs one inertia sum per period.

    Attributes:
        robot: The payload-free robot the plant was built from.
        payload: Payload profile over time.
        friction: Joint friction.
        actuators: Torque (and rate) limits the plant applies to the commanded torques.
        attachment: Where the payload sits, per kg, in its carrying joint.
        mass: The payload mass currently loaded [kg].
    """

    def __init__(
        self,
        robot: RobotModel,
        payload: PayloadSchedule | None = None,
        friction: JointFriction | None = None,
        actuators: ActuatorLimits | None = None,
    ):
        """Build the plant.

        Args:
            robot: The robot without payload (the URDF model).
            payload: Payload profile; no payload when None.
            friction: Joint friction; none when None.
            actuators: Actuator limits; the URDF's effort limits when None
                (:meth:`ActuatorLimits.of`).
        """
        self.robot = robot
        self.payload = payload or PayloadSchedule(np.zeros(1), np.zeros(1))
        self.friction = friction or JointFriction.none(robot.nv)
        self.actuators = actuators or ActuatorLimits.of(robot)
        for name, size in (
            ("Friction", self.friction.viscous.shape[0]),
            ("The actuator limits", self.actuators.torque.shape[0]),
        ):
            if size != robot.nv:
                raise ConfigurationError(
                    f"{name} has {size} entries but robot {robot.name!r} has {robot.nv} joints."
                )
        self.attachment = self.payload.attachment(robot)
        self._model = robot.model.copy()
        self._data = self._model.createData()
        self._body = robot.model.inertias[self.attachment.joint].copy()
        self._has_friction = bool(np.any(self.friction.viscous) or np.any(self.friction.coulomb))
        self.mass = 0.0
        self.load_payload(float(self.payload.masses[0]))
        self._held = np.zeros(robot.nv)

    def __repr__(self) -> str:
        return (
            f"Plant(robot={self.robot.name!r}, payload_times={self.payload.times.tolist()}, "
            f"payload_masses={self.payload.masses.tolist()}, "
            f"interpolation={self.payload.interpolation!r}, "
            f"viscous={self.friction.viscous.tolist()}, coulomb={self.friction.coulomb.tolist()}, "
            f"torque_limit={self.actuators.torque.tolist()})"
        )

    @property
    def nv(self) -> int:
        """Number of joints."""
        return self.robot.nv

    @property
    def model(self) -> pin.Model:
        """The plant's model with the payload currently loaded (read it, do not modify it)."""
        return self._model

    def load_payload(self, mass: float) -> None:
        """Carry ``mass`` [kg] of payload from now on; the joint velocities stay as they are.

        A step in mass is a payload caught by an impulse at that instant, as in the paper's step
        profile (Figure 5). During a ramp the mass grows by a step per control period, which is the
        accreted mass arriving at the end effector's velocity.
        """
        self.mass = mass
        self._model.inertias[self.attachment.joint] = self.attachment.loaded(self._body, mass)

    def acceleration(self, t: float, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> Vector:
        """Joint acceleration [rad/s^2] of the true plant, eq. (1), at time ``t``. Shape (nv,).

        Args:
            t: Time [s]; selects the payload mass, :meth:`PayloadSchedule.mass_at`.
            q: Joint positions [rad]. Shape (nv,).
            v: Joint velocities [rad/s]. Shape (nv,).
            tau: Applied joint torques [N m]. Shape (nv,).
        """
        q = self.robot.check_configuration(q)
        v = self.robot.check_velocity(v)
        tau = finite_array(tau, "tau", (self.nv,))
        self.load_payload(self.payload.mass_at(t))
        return self.accel(q, v, tau)

    def accel(self, q: Vector, v: Vector, tau: Vector, sign: Vector | None = None) -> Vector:
        """Unchecked :meth:`acceleration` with the loaded payload, for the integrator's inner loop.

        Args:
            q: Joint positions [rad], float64. Shape (nv,).
            v: Joint velocities [rad/s], float64. Shape (nv,).
            tau: Applied joint torques [N m], float64. Shape (nv,).
            sign: The sign of the Coulomb friction, ``sign(v)`` when None. Shape (nv,).

        Returns:
            A new array of joint accelerations [rad/s^2]. Shape (nv,).
        """
        if self._has_friction:
            tau = tau - self.friction.torque(v, sign)
        return pin.aba(self._model, self._data, q, v, tau)

    def energy(self, q: ArrayLike, v: ArrayLike) -> tuple[float, float]:
        """Kinetic and potential energy [J] of the plant with the loaded payload.

        The potential energy is Pinocchio's, ``-sum_i m_i g . c_i`` (zero at the base height).
        """
        q = self.robot.check_configuration(q)
        v = self.robot.check_velocity(v)
        kinetic = float(pin.computeKineticEnergy(self._model, self._data, q, v))
        potential = float(pin.computePotentialEnergy(self._model, self._data, q))
        return kinetic, potential

    # -- the sampled loop's control period (one interface for every plant) ------------------------

    def start(self, q: Vector, v: Vector) -> None:
        """Begin a sampled run at joint state ``(q, v)`` with the loaded payload: no torque yet."""
        self._held = np.zeros(self.nv)

    def substeps_for(self, dt: float, requested: int) -> int:
        """RK4 steps per control period ``dt`` [s]: the run's ``requested`` ones."""
        return requested

    def hold(self, tau_cmd: Vector, dt: float) -> Vector:
        """Hold the controller's new command ``tau_cmd`` [N m] over the coming period ``dt`` [s].

        Returns:
            The torque the actuators apply [N m], ``tau_cmd`` after the actuator limits
            (:meth:`ActuatorLimits.apply`, whose rate limit starts from the last held torque).
        """
        actuators = self.actuators
        self._held = actuators.apply(tau_cmd, self._held, dt) if actuators.limited else tau_cmd
        return self._held

    def signals(self) -> dict[str, Vector]:
        """The plant's extra signals at the current instant, for the run's log: none here."""
        return {}

    def advance(self, t: float, q: Vector, v: Vector, dt: float, substeps: int) -> tuple[Vector, Vector]:
        """The joint state ``(q, v)`` at ``t + dt`` under the held torque: ``substeps`` RK4 steps."""
        h = dt / substeps
        held = self._held
        accel = self.accel

        def rhs(t: float, q: Vector, v: Vector) -> Vector:
            return accel(q, v, held)

        for i in range(substeps):
            q, v = rk4_step(rhs, t + i * h, q, v, h)
        return q, v

    def kernel_spec(self, dt: float, steps: int) -> PlantSpec:
        """What the kernel's ``plant.hpp`` runs over ``steps`` control periods of ``dt`` [s].

        Each part's own record (:mod:`nnsmc_pin.boundary`).
        """
        return PlantSpec(
            robot=self.robot,
            attachment=self.attachment,
            changes=kernel_spec_of(self.payload, "the plant's", dt, steps),
            friction=kernel_spec_of(self.friction, "the plant's"),
            actuators=kernel_spec_of(self.actuators, "the plant's"),
        )
