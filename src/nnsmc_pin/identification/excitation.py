"""Excitation trajectories: finite Fourier series per joint, and the limits they keep.

Per joint ``j``, with the base frequency ``w = 2 pi / period`` and ``H`` harmonics (Swevers,
Ganseman, Tukel, de Schutter and van Brussel 1997)::

    q_j(t) = q0_j + sum_l [ a_jl / (w l) sin(w l t) - b_jl / (w l) cos(w l t) ]
    v_j(t) = sum_l [ a_jl cos(w l t) + b_jl sin(w l t) ]
    a_j(t) = sum_l w l [ -a_jl sin(w l t) + b_jl cos(w l t) ]

The series is periodic; it starts and ends each period at rest (``v = a = 0``) when
``sum_l a_jl = 0`` and ``sum_l l b_jl = 0``, which :class:`FourierExcitation` holds by taking the
first harmonic's coefficients from the others. Positions, velocities and accelerations are linear
in the coefficients. The design is :mod:`.excitation_design`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.trajectory import SplineReference

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass(frozen=True)
class FourierExcitation:
    """A finite Fourier series per joint that starts and ends each period at rest.

    Attributes:
        period: The base period ``2 pi / w`` [s].
        sine: The ``a_jl`` [rad/s] of harmonics ``l = 2..H``. Shape (n, H - 1).
        cosine: The ``b_jl`` [rad/s] of harmonics ``l = 2..H``. Shape (n, H - 1).
        offsets: ``q0_j`` [rad]. Shape (n,).
    """

    period: float
    sine: Matrix
    cosine: Matrix
    offsets: Vector

    def __post_init__(self) -> None:
        if not (np.isfinite(self.period) and self.period > 0.0):
            raise ConfigurationError(f"The excitation's period must be > 0 s, got {self.period!r}.")
        sine = np.atleast_2d(np.asarray(self.sine, dtype=float))
        cosine = np.atleast_2d(np.asarray(self.cosine, dtype=float))
        offsets = np.asarray(self.offsets, dtype=float).reshape(-1)
        if sine.shape != cosine.shape or sine.shape[0] != offsets.size:
            raise ConfigurationError(
                f"The excitation needs sine and cosine of shape (n, H - 1) and n offsets, got "
                f"{sine.shape}, {cosine.shape} and {offsets.shape}."
            )
        if not all(np.all(np.isfinite(x)) for x in (sine, cosine, offsets)):
            raise ConfigurationError("The excitation's coefficients must be finite.")
        object.__setattr__(self, "sine", sine)
        object.__setattr__(self, "cosine", cosine)
        object.__setattr__(self, "offsets", offsets)

    @property
    def harmonics(self) -> int:
        """``H``, the number of harmonics, the first included."""
        return int(self.sine.shape[1]) + 1

    @property
    def base_frequency(self) -> float:
        """``w`` [rad/s]."""
        return 2.0 * np.pi / self.period

    def coefficients(self) -> tuple[Matrix, Matrix]:
        """All harmonics' ``(a, b)``, the first's making ``v(0) = a(0) = 0``. Each (n, H)."""
        orders = np.arange(2, self.harmonics + 1)
        first_sine = -self.sine.sum(axis=1, keepdims=True)
        first_cosine = -(self.cosine * orders).sum(axis=1, keepdims=True)
        return np.hstack((first_sine, self.sine)), np.hstack((first_cosine, self.cosine))

    def table(self, times: ArrayLike) -> tuple[Matrix, Matrix, Matrix]:
        """``(q, v, a)`` at ``times`` [s], analytic. Each shape (T, n)."""
        t = np.asarray(times, dtype=float).reshape(-1)
        a, b = self.coefficients()
        w = self.base_frequency
        orders = np.arange(1, self.harmonics + 1)
        phase = w * np.outer(t, orders)  # (T, H)
        sin, cos = np.sin(phase), np.cos(phase)
        q = self.offsets + (sin / (w * orders)) @ a.T - (cos / (w * orders)) @ b.T
        v = cos @ a.T + sin @ b.T
        acc = (-sin * w * orders) @ a.T + (cos * w * orders) @ b.T
        return q, v, acc

    def reference(self, duration: float, step: float = 0.005) -> SplineReference:
        """The excitation as a scenario reference over ``duration`` [s]: a quintic through samples.

        Matching ``q, v, a`` every ``step`` [s] (5 ms), the quintic's deviation from the series is
        of order ``(w H step)^6`` of its amplitude.
        """
        count = int(np.ceil(duration / step - 1e-9)) + 1
        times = np.linspace(0.0, (count - 1) * step, count)
        q, v, a = self.table(times)
        return SplineReference.from_samples(times, q, v, a)


@dataclass(frozen=True)
class ExcitationLimits:
    """What an excitation may reach, per joint.

    Attributes:
        lower: Lowest position [rad]. Shape (n,).
        upper: Highest position [rad]. Shape (n,).
        velocity: Largest ``|v|`` [rad/s]. Shape (n,).
        acceleration: Largest ``|a|`` [rad/s^2]. Shape (n,).
    """

    lower: Vector
    upper: Vector
    velocity: Vector
    acceleration: Vector

    def __post_init__(self) -> None:
        arrays = [
            np.asarray(getattr(self, k), dtype=float).reshape(-1)
            for k in ("lower", "upper", "velocity", "acceleration")
        ]
        lower, upper, velocity, acceleration = arrays
        if not lower.shape == upper.shape == velocity.shape == acceleration.shape:
            raise ConfigurationError(
                "Excitation limits need one entry per joint each, got shapes "
                f"{[x.shape for x in arrays]}."
            )
        if not all(np.all(np.isfinite(x)) for x in arrays) or np.any(upper <= lower):
            raise ConfigurationError(
                f"Excitation position limits must be finite with lower < upper, got {lower.tolist()} "
                f"and {upper.tolist()}."
            )
        if np.any(velocity <= 0.0) or np.any(acceleration <= 0.0):
            raise ConfigurationError(
                f"Excitation velocity and acceleration limits must be > 0, got {velocity.tolist()} "
                f"and {acceleration.tolist()}."
            )
        for name, value in zip(("lower", "upper", "velocity", "acceleration"), arrays, strict=True):
            object.__setattr__(self, name, value)

    @classmethod
    def of_robot(
        cls,
        robot: RobotModel,
        margin: float = 0.1,
        velocity_fraction: float = 0.5,
        acceleration: ArrayLike = 5.0,
        velocity: ArrayLike | None = None,
    ) -> ExcitationLimits:
        """Limits inside ``robot``'s.

        ``margin`` of each position range off both ends (an infinite limit read as +-pi),
        ``velocity_fraction`` of its velocity limit (1 rad/s where it has none, or ``velocity``),
        and ``acceleration`` [rad/s^2].
        """
        lower = np.maximum(robot.model.lowerPositionLimit, -np.pi)
        upper = np.minimum(robot.model.upperPositionLimit, np.pi)
        span = upper - lower
        model_velocity = np.asarray(robot.model.velocityLimit, dtype=float)
        speed = (
            np.where(
                np.isfinite(model_velocity) & (model_velocity > 0),
                velocity_fraction * model_velocity,
                1.0,
            )
            if velocity is None
            else np.broadcast_to(np.asarray(velocity, dtype=float), (robot.nv,))
        )
        return cls(
            lower + margin * span,
            upper - margin * span,
            speed,
            np.broadcast_to(np.asarray(acceleration, dtype=float), (robot.nv,)).copy(),
        )

    def violation(self, excitation: FourierExcitation, times: ArrayLike) -> float:
        """The largest excess over the limits at ``times`` [rad, rad/s or rad/s^2], 0 inside."""
        q, v, a = excitation.table(times)
        excess = np.concatenate(
            (
                (self.lower - q).ravel(),
                (q - self.upper).ravel(),
                (np.abs(v) - self.velocity).ravel(),
                (np.abs(a) - self.acceleration).ravel(),
            )
        )
        return float(max(excess.max(), 0.0))
