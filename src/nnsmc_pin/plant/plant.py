"""The true plant: the URDF robot plus a payload schedule and joint friction, eq. (1).

The plant is what the robot really is. It differs from the controller's nominal model (eq. 2) in
three ways that the controller does not know about:

* a payload at the end effector, a point mass or a rigid body, whose mass follows a profile in
  time: steps or ramps (:class:`PayloadSchedule`);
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

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.boundary import kernel_spec_of
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import PayloadAttachment, RobotModel
from nnsmc_pin.plant.actuators import ActuatorLimits, ActuatorSpec
from nnsmc_pin.plant.integrators import rk4_step
from nnsmc_pin.validation import finite_array

Vector = NDArray[np.float64]


INTERPOLATIONS = ("previous", "linear")
"""How a payload profile joins its samples: held (steps) or linear (ramps)."""


@dataclass(frozen=True)
class PayloadChanges:
    """The kernel record of a payload profile over one run (``plant.hpp``).

    From control period ``steps[i]`` on, the plant carries ``masses[i]`` [kg]
    (:meth:`PayloadSchedule.changes`).
    """

    steps: NDArray[np.int64]
    masses: NDArray[np.float64]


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


@dataclass(frozen=True)
class PayloadSchedule:
    """The payload at the end effector over time: a mass profile and where the payload sits.

    Attributes:
        times: Sample times [s], increasing, the first one 0. Shape (k,).
        masses: Mass at each sample time [kg], >= 0. Shape (k,).
        interpolation: ``"previous"``: each mass holds from its time to the next (steps);
            ``"linear"``: the mass ramps linearly between samples. Constant after the last time.
        offset: The payload's centre of mass in ``frame`` [m]. Shape (3,).
        frame: Frame carrying the payload; the robot's end effector when None.
        inertia: Rotational inertia about the centre of mass in ``frame``'s axes at the largest
            mass of ``masses`` [kg m^2], scaled by ``mass / max(masses)`` at other masses (the
            same body, less dense); a point mass when None. Shape (3, 3).
    """

    times: NDArray[np.float64]
    masses: NDArray[np.float64]
    interpolation: str = "previous"
    offset: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    frame: str | None = None
    inertia: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        times = finite_array(self.times, "payload.times").reshape(-1)
        masses = finite_array(self.masses, "payload.masses").reshape(-1)
        if times.shape != masses.shape or times.size == 0:
            raise ConfigurationError(
                f"payload.times and payload.masses must be lists of equal length >= 1, got "
                f"{times.tolist()} and {masses.tolist()}."
            )
        if times[0] != 0.0 or np.any(np.diff(times) <= 0.0):
            raise ConfigurationError(
                f"payload.times must start at 0 and increase strictly [s], got {times.tolist()}."
            )
        if np.any(masses < 0.0):
            raise ConfigurationError(f"payload.masses must be >= 0 [kg], got {masses.tolist()}.")
        if self.interpolation not in INTERPOLATIONS:
            raise ConfigurationError(
                f"payload.interpolation must be one of {list(INTERPOLATIONS)}, got "
                f"{self.interpolation!r}."
            )
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "masses", masses)
        object.__setattr__(self, "offset", finite_array(self.offset, "payload.offset", (3,)))
        if self.inertia is not None:
            inertia = finite_array(self.inertia, "payload.inertia", (3, 3))
            object.__setattr__(self, "inertia", inertia)

    def mass_at(self, t: float) -> float:
        """Payload mass at time ``t`` [s], in [kg]."""
        if self.interpolation == "linear":
            return float(np.interp(t, self.times, self.masses))
        return float(self.masses[np.searchsorted(self.times, t, side="right") - 1])

    def changes(self, dt: float, steps: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """The mass of each control period, as the periods where it changes and its new values.

        The one rule of both engines: the mass is sampled at the control instants ``k dt`` and held
        over the period. A step of ``"previous"`` takes effect at the first control instant at or
        after its time (``ceil(t / dt)``, with a 1e-9 guard against rounding); a ramp of
        ``"linear"`` becomes a staircase of one step per period, ``mass_at(k dt)``.

        Returns:
            ``(first_steps, masses)``: period ``k`` carries ``masses[i]`` for the last ``i`` with
            ``first_steps[i] <= k``. ``first_steps[0]`` is 0 and the entries increase.
        """
        if self.interpolation == "previous":
            first = np.array([math.ceil(t / dt - 1e-9) for t in self.times], dtype=np.int64)
            keep = np.append(first[1:] != first[:-1], True)  # two switches in one period: the last
            first, masses = first[keep], self.masses[keep]
            first[0] = 0
            return first[first < max(steps, 1)], masses[first < max(steps, 1)]
        ramps = [0]
        for i in np.flatnonzero(self.masses[1:] != self.masses[:-1]):
            lo = math.ceil(self.times[i] / dt - 1e-9)
            hi = math.ceil(self.times[i + 1] / dt - 1e-9)
            ramps.extend(range(max(lo, 1), min(hi, steps - 1) + 1))
        first = np.unique(np.array(ramps, dtype=np.int64))
        masses = np.interp(first * dt, self.times, self.masses)
        change = np.append(True, masses[1:] != masses[:-1])
        return first[change], masses[change]

    @property
    def step_time(self) -> float | None:
        """Time of the first mass change [s], or None for a constant payload."""
        changed = np.flatnonzero(self.masses[1:] != self.masses[:-1])
        if changed.size == 0:
            return None
        return float(self.times[changed[0] + (1 if self.interpolation == "previous" else 0)])

    @property
    def settle_time(self) -> float | None:
        """Time from which the mass stays constant [s] (the end of the last change), or None."""
        changed = np.flatnonzero(self.masses[1:] != self.masses[:-1])
        return None if changed.size == 0 else float(self.times[changed[-1] + 1])

    def scaled(self, factor: float) -> PayloadSchedule:
        """The same body ``factor`` (>= 0) times as heavy: every mass and the inertia scaled."""
        factor = float(factor)
        inertia = None if self.inertia is None else self.inertia * factor
        return replace(self, masses=self.masses * factor, inertia=inertia)

    def shifted(self, delay: float) -> PayloadSchedule:
        """The same profile ``delay`` [s] later (earlier when negative).

        The mass at ``t`` becomes the mass at ``t - delay``, with the profile's initial mass before
        it starts.
        """
        times = self.times[1:] + float(delay)
        inside = times > 0.0
        if delay < 0.0:  # the profile started before 0: start from its mass at -delay
            first = self.mass_at(-float(delay))
            keep = np.flatnonzero(inside)
            return replace(
                self,
                times=np.concatenate(([0.0], times[keep])),
                masses=np.concatenate(([first], self.masses[1:][keep])),
            )
        if self.interpolation == "linear" and delay > 0.0:  # hold the initial mass until the ramp
            return replace(
                self,
                times=np.concatenate(([0.0, float(delay)], times)),
                masses=np.concatenate((self.masses[:1], self.masses)),
            )
        return replace(self, times=np.concatenate(([0.0], times)))

    @property
    def inertia_per_kg(self) -> NDArray[np.float64] | None:
        """The rotational inertia per kg of payload [m^2], or None for a point mass. Shape (3, 3)."""
        top = float(self.masses.max())
        return None if self.inertia is None or top == 0.0 else self.inertia / top

    def attachment(self, robot: RobotModel) -> PayloadAttachment:
        """Where the payload sits on ``robot``, per kg (:meth:`RobotModel.payload_attachment`)."""
        return robot.payload_attachment(self.offset, self.frame, self.inertia_per_kg)

    def kernel_spec(self, dt: float, steps: int) -> PayloadChanges:
        """What the kernel's ``plant.hpp`` loads over ``steps`` periods of ``dt`` [s]."""
        return PayloadChanges(*self.changes(dt, steps))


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
        held, :mod:`~nnsmc_pin.plant.rosenbrock`). The kernel's ``plant.hpp`` computes the same.
        """
        v = np.asarray(v, dtype=float)
        return self.viscous * v + self.coulomb * (np.sign(v) if sign is None else sign)

    def kernel_spec(self) -> JointFriction:
        """What the kernel's ``plant.hpp`` subtracts: this record itself."""
        return self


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
            self.robot,
            self.attachment,
            kernel_spec_of(self.payload, "the plant's", dt, steps),
            kernel_spec_of(self.friction, "the plant's"),
            kernel_spec_of(self.actuators, "the plant's"),
        )
