"""The input guards of a controller step: the bounds a measured state must keep to be used.

A state outside them is a fault (:attr:`~nnsmc_pin.controllers.controller_step.StepStatus.OUT_OF_RANGE`)
that never reaches the adapted state; a non-finite one always is
(:attr:`~nnsmc_pin.controllers.controller_step.StepStatus.NON_FINITE_STATE`), whatever the guards.
The clock's bounds are here too: the periods a step may skip and how far from the period grid its
``t`` may be.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.validation import check_scalar

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class InputGuards:
    """Bounds on the measured state, and on the periods a step may skip.

    Attributes:
        position_min: Lowest admissible ``q`` [rad], a number or one per joint; None for none.
        position_max: Highest admissible ``q`` [rad]; None for none.
        velocity_limit: Largest admissible ``|v|`` [rad/s], > 0; None for none.
        max_missed: More periods than this since the last good step, missed or faulted alike, is a
            TIME_JUMP fault (libfranka stops after about 20 lost packets).
        time_tolerance: How far ``t - t_good`` may be from a whole number of periods, as a fraction
            of a period in ``[0, 0.5)``. ``t`` is the period grid's time ``k dt`` (a frame's ``t``),
            not a jittery sensor stamp: the tolerance absorbs rounding, not jitter.
    """

    position_min: ArrayLike | None = None
    position_max: ArrayLike | None = None
    velocity_limit: ArrayLike | None = None
    max_missed: int = 20
    time_tolerance: float = 0.25

    def checked(self, nv: int) -> InputGuards:
        """These guards with one float per joint of an ``nv``-joint arm.

        Raises:
            ConfigurationError: A bound that is not numbers, of another size, NaN, a minimum not
                below its maximum, a velocity limit <= 0, ``max_missed`` not an integer >= 0, or
                ``time_tolerance`` outside ``[0, 0.5)``.
        """
        check_scalar(self.max_missed, "max_missed", integer=True, minimum=0)
        tolerance = check_scalar(
            self.time_tolerance,
            "time_tolerance",
            minimum=0.0,
            below=0.5,
            unit="periods",
            hint="0.25 by default; from 0.5 on a step could be taken for the period beside it.",
        )
        low = _bound(self.position_min, "position_min", "rad", nv)
        high = _bound(self.position_max, "position_max", "rad", nv)
        speed = _bound(self.velocity_limit, "velocity_limit", "rad/s", nv)
        if low is not None and high is not None and not (low < high).all():
            raise ConfigurationError(
                f"position_min {low.tolist()} must be below position_max {high.tolist()} [rad] at "
                "every joint: swap them or widen the range."
            )
        if speed is not None and not (speed > 0.0).all():
            raise ConfigurationError(
                f"velocity_limit must be > 0 [rad/s] per joint (inf for none), got {speed.tolist()}."
            )
        return replace(
            self,
            position_min=low,
            position_max=high,
            velocity_limit=speed,
            max_missed=int(self.max_missed),
            time_tolerance=float(tolerance),
        )

    @classmethod
    def of_urdf(cls, robot: object, velocity: bool = True, max_missed: int = 20) -> InputGuards:
        """The URDF's joint ranges (and velocity limits) of ``robot`` (a RobotModel) as guards.

        A joint without a finite range (or with 0 as its velocity limit) is unbounded.
        """
        model = robot.model  # type: ignore[attr-defined]
        low = np.array(model.lowerPositionLimit, dtype=float)
        high = np.array(model.upperPositionLimit, dtype=float)
        bounded = np.isfinite(low) & np.isfinite(high) & (low < high)
        speed = np.array(model.velocityLimit, dtype=float)
        return cls(
            position_min=np.where(bounded, low, -np.inf),
            position_max=np.where(bounded, high, np.inf),
            velocity_limit=np.where(speed > 0.0, speed, np.inf) if velocity else None,
            max_missed=max_missed,
        )


def _bound(value: ArrayLike | None, name: str, unit: str, nv: int) -> Vector | None:
    if value is None:
        return None
    try:
        array = np.broadcast_to(np.asarray(value, dtype=float), (nv,)).copy()
    except (TypeError, ValueError) as e:
        raise ConfigurationError(
            f"{name} must be one number or one per joint ({nv}) [{unit}], got {value!r}."
        ) from e
    if np.isnan(array).any():
        raise ConfigurationError(
            f"{name} has NaN, got {array.tolist()} [{unit}]: give a number, or inf for no bound."
        )
    return array
