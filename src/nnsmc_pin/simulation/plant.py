"""The true plant: the URDF robot plus a payload schedule and joint friction, eq. (1).

The plant is what the robot really is. It differs from the controller's nominal model (eq. 2) in
two ways that the controller does not know about:

* a point-mass payload at the end effector, piecewise constant in time (:class:`PayloadSchedule`);
* joint friction ``tau_f = f1 qdot + f2 sign(qdot)`` (Table 2, "Disturbance"; the ``F_d qdot +
  F_s(qdot)`` of eq. 1), which Pinocchio's ``aba`` ignores, so the plant subtracts it itself.

Forward dynamics is ``qddot = M(q)^-1 (tau - tau_f - C(q, qdot) qdot - G(q))``, computed by ``pin.aba``
on the model of the active payload level.

Coulomb friction uses ``sign(0) = 0`` (``numpy.sign``) and no smoothing: the discontinuity at zero
velocity is not located by the fixed-step integrator, so a step across a velocity reversal sees a
one-sided friction torque at each Runge-Kutta stage. The resulting error is of order
``h f2 / M_ii`` in velocity per crossing: about 5e-6 rad/s for joints 2 and 3 at h = 1 ms, and
3.6e-3 rad/s for joint 1 in the near-vertical pose where M_11 is 5.5e-4 kg m^2, that is a position
error of a few microradians, far below the tracking errors studied here. Without a stiction model,
a joint whose velocity stays near zero dithers within that band instead of sticking.

Payload changes are instantaneous and keep the joint velocities continuous: the payload is caught
by an impulse at the switching time, as in the paper's step profile (Figure 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.validation import finite_array

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class PayloadSchedule:
    """Piecewise-constant payload mass at the end effector.

    Attributes:
        times: Switching times [s], increasing, the first one 0. Shape (k,).
        masses: Mass from each switching time on [kg], >= 0. Shape (k,).
    """

    times: NDArray[np.float64]
    masses: NDArray[np.float64]

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        masses = np.asarray(self.masses, dtype=float)
        if times.ndim != 1 or times.shape != masses.shape or times.size == 0:
            raise ConfigurationError(
                f"payload.times and payload.masses must be lists of equal length >= 1, got "
                f"{times.tolist()} and {masses.tolist()}."
            )
        if times[0] != 0.0 or np.any(np.diff(times) <= 0.0) or not np.all(np.isfinite(times)):
            raise ConfigurationError(
                f"payload.times must start at 0 and increase strictly [s], got {times.tolist()}."
            )
        if np.any(masses < 0.0) or not np.all(np.isfinite(masses)):
            raise ConfigurationError(f"payload.masses must be >= 0 [kg], got {masses.tolist()}.")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "masses", masses)

    def mass_at(self, t: float) -> float:
        """Payload mass at time ``t`` [kg]."""
        return float(self.masses[np.searchsorted(self.times, t, side="right") - 1])

    @property
    def step_time(self) -> float | None:
        """Time of the first mass change [s], or None for a constant payload."""
        return float(self.times[1]) if self.times.size > 1 else None


@dataclass(frozen=True)
class JointFriction:
    """Viscous plus Coulomb joint friction, ``tau_f = f1 qdot + f2 sign(qdot)``.

    Attributes:
        viscous: f1 [N m s/rad], >= 0. Shape (nv,).
        coulomb: f2 [N m], >= 0. Shape (nv,).
    """

    viscous: Vector
    coulomb: Vector

    def __post_init__(self) -> None:
        viscous = finite_array(self.viscous, "viscous friction").astype(float).reshape(-1)
        coulomb = finite_array(self.coulomb, "coulomb friction").astype(float).reshape(-1)
        if viscous.shape != coulomb.shape:
            raise ConfigurationError(
                f"Viscous and Coulomb friction need one entry per joint each, got shapes "
                f"{viscous.shape} and {coulomb.shape}."
            )
        if np.any(viscous < 0.0) or np.any(coulomb < 0.0):
            raise ConfigurationError(
                f"Friction coefficients must be >= 0, got viscous={viscous}, coulomb={coulomb}."
            )
        object.__setattr__(self, "viscous", viscous)
        object.__setattr__(self, "coulomb", coulomb)

    @classmethod
    def none(cls, nv: int) -> JointFriction:
        """No friction on ``nv`` joints."""
        return cls(np.zeros(nv), np.zeros(nv))

    def torque(self, v: ArrayLike, sign: Vector | None = None) -> Vector:
        """Friction torque [N m] opposing the joint velocity ``v`` [rad/s], sign(0) = 0. Shape (nv,).

        ``sign`` replaces ``sign(v)`` in the Coulomb term when given (a Jacobian with the sign
        held, :mod:`~nnsmc_pin.simulation.rosenbrock`). The kernel's ``plant.hpp`` computes the same.
        """
        v = np.asarray(v, dtype=float)
        return self.viscous * v + self.coulomb * (np.sign(v) if sign is None else sign)


class Plant:
    """The simulated robot: URDF model, payload schedule and joint friction.

    One :class:`RobotModel` is built per payload level at construction (with
    :meth:`RobotModel.with_payload`), so switching the payload during a run costs nothing.

    Attributes:
        robot: The payload-free robot the plant was built from.
        payload: Payload mass over time.
        friction: Joint friction.
        levels: One model per payload level, ``levels[i]`` carrying ``payload.masses[i]``.
    """

    def __init__(
        self,
        robot: RobotModel,
        payload: PayloadSchedule | None = None,
        friction: JointFriction | None = None,
        payload_offset: ArrayLike = (0.0, 0.0, 0.0),
        payload_frame: str | None = None,
    ):
        """Build the plant.

        Args:
            robot: The robot without payload (the URDF model).
            payload: Payload schedule; no payload when None.
            friction: Joint friction; none when None.
            payload_offset: Position of the point mass in ``payload_frame`` [m]. Shape (3,).
            payload_frame: Frame carrying the payload; the robot's end effector by default.
        """
        self.robot = robot
        self.payload = payload or PayloadSchedule(np.zeros(1), np.zeros(1))
        self.friction = friction or JointFriction.none(robot.nv)
        if self.friction.viscous.shape != (robot.nv,):
            raise ConfigurationError(
                f"Friction has {self.friction.viscous.shape[0]} entries but robot {robot.name!r} "
                f"has {robot.nv} joints."
            )
        self.levels: tuple[RobotModel, ...] = tuple(
            robot.with_payload(float(mass), payload_offset, payload_frame)
            for mass in self.payload.masses
        )
        self._models = [level.model for level in self.levels]
        self._datas = [level.model.createData() for level in self.levels]
        self._has_friction = bool(np.any(self.friction.viscous) or np.any(self.friction.coulomb))

    def __repr__(self) -> str:
        return (
            f"Plant(robot={self.robot.name!r}, payload_times={self.payload.times.tolist()}, "
            f"payload_masses={self.payload.masses.tolist()}, "
            f"viscous={self.friction.viscous.tolist()}, coulomb={self.friction.coulomb.tolist()})"
        )

    @property
    def nv(self) -> int:
        """Number of joints."""
        return self.robot.nv

    def level_steps(self, dt: float) -> list[int]:
        """First control period of each payload level for control period ``dt`` [s].

        The one rule of both engines: a switch takes effect at the first control instant at or
        after its time (``ceil(t / dt)``, with a 1e-9 guard against rounding). Shape (levels,),
        the first entry 0.
        """
        return [math.ceil(t / dt - 1e-9) for t in self.payload.times]

    def level_at(self, t: float) -> int:
        """Index of the payload level active at time ``t`` [s] (a switch applies from its time on)."""
        return int(np.searchsorted(self.payload.times, t, side="right") - 1)

    def payload_mass(self, t: float) -> float:
        """Payload mass at time ``t`` [s], in [kg]."""
        return self.payload.mass_at(t)

    def acceleration(self, t: float, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> Vector:
        """Joint acceleration [rad/s^2] of the true plant, eq. (1). Shape (nv,).

        Args:
            t: Time [s]; selects the payload level.
            q: Joint positions [rad]. Shape (nv,).
            v: Joint velocities [rad/s]. Shape (nv,).
            tau: Applied joint torques [N m]. Shape (nv,).
        """
        q = self.robot.check_configuration(q)
        v = self.robot.check_velocity(v)
        tau = finite_array(tau, "tau", (self.nv,))
        return self.accel(self.level_at(t), q, v, tau)

    def accel(self, level: int, q: Vector, v: Vector, tau: Vector, sign: Vector | None = None) -> Vector:
        """Unchecked :meth:`acceleration` for the integrator's inner loop.

        Args:
            level: Payload level index, see :meth:`level_at`.
            q: Joint positions [rad], float64. Shape (nv,).
            v: Joint velocities [rad/s], float64. Shape (nv,).
            tau: Applied joint torques [N m], float64. Shape (nv,).
            sign: The sign of the Coulomb friction, ``sign(v)`` when None. Shape (nv,).

        Returns:
            A new array of joint accelerations [rad/s^2]. Shape (nv,).
        """
        if self._has_friction:
            tau = tau - self.friction.torque(v, sign)
        return pin.aba(self._models[level], self._datas[level], q, v, tau)

    def energy(self, level: int, q: ArrayLike, v: ArrayLike) -> tuple[float, float]:
        """Kinetic and potential energy [J] of the plant at payload ``level``.

        The potential energy is Pinocchio's, ``-sum_i m_i g . c_i`` (zero at the base height).
        """
        q = self.robot.check_configuration(q)
        v = self.robot.check_velocity(v)
        model, data = self._models[level], self._datas[level]
        kinetic = float(pin.computeKineticEnergy(model, data, q, v))
        potential = float(pin.computePotentialEnergy(model, data, q))
        return kinetic, potential
