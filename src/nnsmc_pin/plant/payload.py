"""The payload the plant carries: its mass over time, steps or ramps, and the changes engines load."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import PayloadAttachment, RobotModel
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
        steps_changed, masses = self.changes(dt, steps)
        return PayloadChanges(steps=steps_changed, masses=masses)
