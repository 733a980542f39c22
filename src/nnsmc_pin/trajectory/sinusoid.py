"""The paper's sinusoidal reference, eq. (44)-(45), and its kernel record."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.trajectory.sample import ReferenceSample
from nnsmc_pin.validation import finite_array


@dataclass(frozen=True)
class SinusoidSpec:
    """The kernel record of a sinusoidal reference (``trajectory.hpp``), each shape (n,)."""

    offset: NDArray[np.float64]
    amplitude: NDArray[np.float64]
    omega: NDArray[np.float64]
    phase: NDArray[np.float64]
    speed: NDArray[np.float64]
    curvature: NDArray[np.float64]


@dataclass(frozen=True)
class SinusoidalReference:
    """``q_d(t) = offset + amplitude sin(2 pi t / period + phase)`` per joint, eq. (44)-(45).

    Attributes:
        offset: [rad]. Shape (n,).
        amplitude: [rad]. Shape (n,).
        period: [s], positive. Shape (n,).
        phase: [rad]. Shape (n,).
        omega: ``2 pi / period`` [rad/s], computed from ``period``. Shape (n,).
    """

    offset: NDArray[np.float64]
    amplitude: NDArray[np.float64]
    period: NDArray[np.float64]
    phase: NDArray[np.float64]
    omega: NDArray[np.float64] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        offset = finite_array(self.offset, "offset")
        n = offset.shape
        if offset.ndim != 1:
            raise ConfigurationError(f"Reference offset must be a vector, got shape {n}.")
        for name in ("offset", "amplitude", "period", "phase"):
            value = np.broadcast_to(finite_array(getattr(self, name), name), n).astype(float)
            object.__setattr__(self, name, value)
        if np.any(self.period <= 0.0):
            raise ConfigurationError(f"Reference periods must be positive [s], got {self.period}.")
        object.__setattr__(self, "omega", 2.0 * np.pi / self.period)

    @classmethod
    def from_degrees(
        cls, offset: ArrayLike, amplitude: ArrayLike, period: ArrayLike, phase: ArrayLike
    ) -> SinusoidalReference:
        """Build from offsets, amplitudes and phases in [deg], as the paper prints them."""
        return cls(
            np.deg2rad(finite_array(offset, "offset")),
            np.deg2rad(finite_array(amplitude, "amplitude")),
            finite_array(period, "period"),
            np.deg2rad(finite_array(phase, "phase")),
        )

    @property
    def dof(self) -> int:
        """Number of joints."""
        return int(self.offset.shape[0])

    def sampler(self) -> Callable[[ArrayLike], ReferenceSample]:
        """``t -> ReferenceSample`` with the constants precomputed, for hot loops.

        A time [s] gives fields of shape (n,), and times of shape (T, 1) give fields of shape
        (T, n). The native kernel's ``reference.hpp`` binds the same constants.
        """
        return partial(
            _sinusoid, self.offset, self.amplitude, self.omega, self.phase, self.speed, self.curvature
        )

    @property
    def speed(self) -> NDArray[np.float64]:
        """``amplitude omega`` [rad/s], the velocity amplitude. Shape (n,)."""
        return self.amplitude * self.omega

    @property
    def curvature(self) -> NDArray[np.float64]:
        """``-amplitude omega^2`` [rad/s^2]: the acceleration is ``curvature sin(angle)``. Shape (n,)."""
        return -self.amplitude * self.omega**2

    def __call__(self, t: float) -> ReferenceSample:
        """Sample the reference at time ``t`` [s]."""
        return self.sampler()(t)

    def table(
        self, t: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Desired positions, velocities and accelerations at many times. Each (len(t), n)."""
        q, v, a = self.sampler()(np.asarray(t, dtype=float)[:, None])
        return q, v, a

    def positions(self, t: ArrayLike) -> NDArray[np.float64]:
        """Desired positions at many times [rad]. Shape (len(t), n)."""
        return self.table(t)[0]

    def kernel_spec(self) -> SinusoidSpec:
        """What the kernel samples (:mod:`nnsmc_pin.boundary`), with this side's floats."""
        return SinusoidSpec(
            offset=self.offset,
            amplitude=self.amplitude,
            omega=self.omega,
            phase=self.phase,
            speed=self.speed,
            curvature=self.curvature,
        )


def _sinusoid(
    offset: NDArray[np.float64],
    amplitude: NDArray[np.float64],
    omega: NDArray[np.float64],
    phase: NDArray[np.float64],
    speed: NDArray[np.float64],
    curvature: NDArray[np.float64],
    t: ArrayLike,
) -> ReferenceSample:
    """Eq. (44)-(45) and their first two derivatives at ``t`` [s].

    ``speed`` is ``amplitude omega`` and ``curvature`` is ``-amplitude omega^2``.

    The one implementation of the sinusoid: :class:`SinusoidalReference` binds the constants with
    :meth:`SinusoidalReference.sampler`, and ``t`` broadcasts against them.
    """
    # ``t`` is a time [s] or an array of times; either broadcasts against the constants.
    angle = omega * cast("NDArray[np.float64]", t) + phase
    sin = np.sin(angle)
    return ReferenceSample(offset + amplitude * sin, speed * np.cos(angle), curvature * sin)
