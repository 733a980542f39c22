"""Actuator limits: the torque the plant can deliver, whatever the controller commands.

A real joint drive saturates. The plant applies ``tau = clip(tau_cmd, -limit, limit)`` per joint,
with the URDF's ``effort`` limits as the default limit, and optionally a rate limit: in sampled mode
the applied torque moves by at most ``rate dt`` per control period, starting from zero torque at
``t = 0`` (a drive switched on at rest). The controller is not told: it keeps adapting on its own
command, as a controller without a torque sensor would.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class ActuatorSpec:
    """The kernel record of the actuator limits (``actuators.hpp``).

    Torque [N m], rate [N m/s] or None, and whether any limit can act.
    """

    torque: Vector
    rate: Vector | None
    limited: bool


@dataclass(frozen=True)
class ActuatorLimits:
    """Per-joint torque and torque-rate limits of the drives.

    Attributes:
        torque: Largest deliverable ``|tau_i|`` [N m], > 0; ``inf`` for none. Shape (nv,).
        rate: Largest ``|dtau_i/dt|`` [N m/s], > 0, or None for no rate limit. Shape (nv,).
    """

    torque: Vector
    rate: Vector | None = None

    def __post_init__(self) -> None:
        torque = _limits(self.torque, "torque_limit", "N m")
        object.__setattr__(self, "torque", torque)
        if self.rate is not None:
            rate = _limits(self.rate, "rate_limit", "N m/s", torque.shape)
            object.__setattr__(self, "rate", None if np.all(np.isinf(rate)) else rate)

    @classmethod
    def of(
        cls, robot: RobotModel, torque: ArrayLike | None = None, rate: ArrayLike | None = None
    ) -> ActuatorLimits:
        """The limits of ``robot``'s drives.

        ``torque`` [N m] or, when None, the URDF's effort limits (a joint without one, 0 or inf in
        the model, is unlimited); ``rate`` [N m/s] or none.
        """
        if torque is None:
            effort = np.array(robot.model.effortLimit, dtype=float)
            torque = np.where((effort > 0.0) & np.isfinite(effort), effort, np.inf)
        rate = None if rate is None else _per_joint(rate, "rate_limit", robot.nv)
        return cls(_per_joint(torque, "torque_limit", robot.nv), rate)

    @classmethod
    def none(cls, nv: int) -> ActuatorLimits:
        """Ideal torque sources on ``nv`` joints."""
        return cls(np.full(nv, np.inf))

    @property
    def limited(self) -> bool:
        """Whether any limit can act."""
        return self.rate is not None or bool(np.isfinite(self.torque).any())

    def kernel_spec(self) -> ActuatorSpec:
        """What the kernel's ``actuators.hpp`` applies (:mod:`nnsmc_pin.boundary`)."""
        return ActuatorSpec(torque=self.torque, rate=self.rate, limited=self.limited)

    def clip(self, tau_cmd: Vector) -> Vector:
        """The deliverable torque [N m] for the command ``tau_cmd`` [N m]. Shape (nv,)."""
        return np.minimum(np.maximum(tau_cmd, -self.torque), self.torque)

    def apply(self, tau_cmd: Vector, tau_before: Vector, dt: float) -> Vector:
        """The torque [N m] delivered over a control period of ``dt`` [s], after ``tau_before``.

        The rate limit first (the drive's slew from the previous period's torque), then the torque
        limit. The kernel's ``actuators.hpp`` computes the same. Shape (nv,).
        """
        if self.rate is not None:
            step = self.rate * dt
            tau_cmd = np.minimum(np.maximum(tau_cmd, tau_before - step), tau_before + step)
        return self.clip(tau_cmd)


def _per_joint(value: ArrayLike, name: str, nv: int) -> Vector:
    try:
        return np.broadcast_to(np.asarray(value, dtype=float), (nv,)).copy()
    except (TypeError, ValueError) as e:
        raise ConfigurationError(
            f"{name} must be one number or one per joint ({nv}), got {value!r}."
        ) from e


def _limits(value: ArrayLike, name: str, unit: str, shape: tuple[int, ...] | None = None) -> Vector:
    try:
        limits = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as e:
        raise ConfigurationError(f"{name} must be numbers [{unit}], got {value!r}.") from e
    if shape is not None and limits.shape != shape:
        raise ConfigurationError(
            f"{name} needs one entry per joint, {shape[0]}, got {limits.tolist()} [{unit}]."
        )
    if np.isnan(limits).any() or not (limits > 0.0).all():
        raise ConfigurationError(
            f"{name} must be > 0 [{unit}] per joint (inf for no limit), got {limits.tolist()}."
        )
    return limits
