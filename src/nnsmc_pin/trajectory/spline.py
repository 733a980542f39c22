"""References as data: a piecewise polynomial through waypoints or samples, and its kernel record."""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ReferenceDataError
from nnsmc_pin.trajectory.arrays import finite_samples, joint_samples, sample_times
from nnsmc_pin.trajectory.sample import ReferenceSample

if TYPE_CHECKING:
    from scipy.interpolate import PPoly


@dataclass(frozen=True)
class PiecewisePolynomialSpec:
    """The kernel record of a spline reference (``trajectory.hpp``).

    Row ``i count + j`` of each table is power ``degree - j`` of piece ``i``, one column per joint.
    """

    breaks: NDArray[np.float64]
    coefficients: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    degree: int


@dataclass(frozen=True, eq=False)
class SplineReference:
    """A piecewise polynomial per joint: the one form of waypoint, sampled and table references.

    On piece ``i`` (``breaks[i] <= t < breaks[i + 1]``) the reference is
    ``q_d(t) = sum_j coefficients[i, j] s^(degree - j)`` with ``s = t - breaks[i]``: scipy's
    ``PPoly`` convention with the piece axis first. Times before the first break use the first
    piece and times from the last break on the last one, so the end polynomials extrapolate: a run
    should stay within [:attr:`start`, :attr:`end`] (:meth:`check_covers`).

    The velocity and acceleration coefficients are computed once, and ``q_d, q_d', q_d''`` are
    evaluated with Horner's rule in an order the native kernel's ``trajectory.hpp`` repeats, so
    that both engines compute the same floats. A polynomial of degree below 2 is padded with
    leading zero coefficients to degree 2.

    Attributes:
        breaks: Piece boundaries [s], strictly increasing. Shape (k + 1,), k >= 1.
        coefficients: Position coefficients, highest power first; the one of ``s^p`` is in
            [rad / s^p]. Shape (k, degree + 1, n).
        velocity_coefficients: Those of ``q_d'``, computed. Shape (k, degree, n).
        acceleration_coefficients: Those of ``q_d''``, computed. Shape (k, degree - 1, n).
    """

    breaks: NDArray[np.float64]
    coefficients: NDArray[np.float64]
    velocity_coefficients: NDArray[np.float64] = field(init=False, repr=False)
    acceleration_coefficients: NDArray[np.float64] = field(init=False, repr=False)
    _sample: Callable[[ArrayLike], ReferenceSample] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        breaks = sample_times(self.breaks, "breaks")
        coefficients = finite_samples(self.coefficients, "coefficients", 3)
        pieces, order, dof = coefficients.shape
        if pieces != breaks.size - 1 or order < 1 or dof < 1:
            raise ReferenceDataError(
                f"coefficients must have shape (pieces, degree + 1, joints) with pieces = "
                f"len(breaks) - 1 = {breaks.size - 1}, got shape {coefficients.shape}."
            )
        if order < 3:  # degree 2 at least, so that q_d'' has a coefficient
            padding = np.zeros((pieces, 3 - order, dof))
            coefficients = np.concatenate([padding, coefficients], axis=1)
        velocity = _derivative(coefficients)
        acceleration = _derivative(velocity)
        # One (3, n) row per power: q_d, q_d', q_d'' evaluated together, the derivatives padded
        # with leading zeros (0 s + c = c exactly, so the padding changes no result).
        stacked = np.zeros((pieces, coefficients.shape[1], 3, dof))
        stacked[:, :, 0] = coefficients
        stacked[:, 1:, 1] = velocity
        stacked[:, 2:, 2] = acceleration
        for name, value in (
            ("breaks", breaks),
            ("coefficients", coefficients),
            ("velocity_coefficients", velocity),
            ("acceleration_coefficients", acceleration),
        ):
            value.flags.writeable = False  # the derivatives must not go stale
            object.__setattr__(self, name, value)
        stacked.flags.writeable = False
        rows = [tuple(piece) for piece in stacked]
        sample = partial(_piecewise_polynomial, tuple(breaks.tolist()), breaks, stacked, rows)
        object.__setattr__(self, "_sample", sample)

    @classmethod
    def from_waypoints(cls, times: ArrayLike, positions: ArrayLike) -> SplineReference:
        """Join waypoints with a clamped cubic spline: C2, at rest at the first and last waypoint.

        The spline passes through every waypoint, its acceleration is continuous, and its
        velocity is zero at both ends (scipy's ``CubicSpline(..., bc_type="clamped")``).

        Args:
            times: Waypoint times [s], strictly increasing. Shape (T,), T >= 2.
            positions: Joint positions [rad], one row per time. Shape (T, n).

        Raises:
            ReferenceDataError: Times not strictly increasing, fewer than 2 waypoints, non-finite
                values, or positions not of shape (T, n).
        """
        t = sample_times(times, "times")
        q = joint_samples(positions, "positions", t.size)
        return cls._from_ppoly(
            lambda interpolate: interpolate.CubicSpline(t, q, axis=0, bc_type="clamped")
        )

    @classmethod
    def from_waypoints_deg(cls, times: ArrayLike, positions_deg: ArrayLike) -> SplineReference:
        """:meth:`from_waypoints` with positions in [deg], as scenario files write them."""
        t = sample_times(times, "times")
        return cls.from_waypoints(t, np.deg2rad(joint_samples(positions_deg, "positions_deg", t.size)))

    @classmethod
    def from_samples(
        cls,
        t: ArrayLike,
        q: ArrayLike,
        v: ArrayLike | None = None,
        a: ArrayLike | None = None,
    ) -> SplineReference:
        """Interpolate sampled positions, and velocities and accelerations where given.

        - ``q``, ``v`` and ``a``: the quintic Hermite interpolant, which matches all three at
          every sample; C2.
        - ``q`` and ``v``: the cubic Hermite interpolant, which matches both; the acceleration
          is then only piecewise continuous (it jumps at the samples).
        - ``q`` only: the not-a-knot cubic spline through the samples; C2.

        Args:
            t: Sample times [s], strictly increasing. Shape (T,), T >= 2.
            q: Positions [rad]. Shape (T, n).
            v: Velocities [rad/s], or None. Shape (T, n).
            a: Accelerations [rad/s^2], or None; needs ``v``. Shape (T, n).

        Raises:
            ReferenceDataError: ``a`` without ``v``, times not strictly increasing, fewer than 2
                samples, non-finite values, or arrays not of shape (T, n).
        """
        times = sample_times(t, "t")
        positions = joint_samples(q, "q", times.size)
        dof = positions.shape[1]
        if v is None:
            if a is not None:
                raise ReferenceDataError(
                    "Accelerations a were given without velocities v: give v too (the quintic "
                    "Hermite interpolant needs both), or leave a out."
                )
            return cls._from_ppoly(lambda interpolate: interpolate.CubicSpline(times, positions, axis=0))
        velocities = joint_samples(v, "v", times.size, dof)
        if a is None:
            return cls._from_ppoly(
                lambda interpolate: interpolate.CubicHermiteSpline(times, positions, velocities, axis=0)
            )
        accelerations = joint_samples(a, "a", times.size, dof)
        derivatives = np.stack([positions, velocities, accelerations], axis=1)  # (T, 3, n)
        return cls._from_ppoly(
            lambda interpolate: interpolate.PPoly.from_bernstein_basis(
                interpolate.BPoly.from_derivatives(times, derivatives)
            )
        )

    @classmethod
    def _from_ppoly(cls, build: Callable[[ModuleType], PPoly]) -> SplineReference:
        """Our form of the piecewise polynomial ``build(scipy.interpolate)``, axis 0 along samples.

        scipy is imported here, when a spline is built, not with the package: its import costs
        more than a whole sinusoidal run's setup.
        """
        from scipy import interpolate

        try:
            poly = build(interpolate)
        except ValueError as e:  # the inputs were checked; this is a safety net
            raise ReferenceDataError(f"scipy could not interpolate the reference: {e}") from e
        return cls(np.array(poly.x, dtype=float), np.ascontiguousarray(np.moveaxis(poly.c, 0, 1)))

    @property
    def dof(self) -> int:
        """Number of joints."""
        return int(self.coefficients.shape[2])

    @property
    def degree(self) -> int:
        """Degree of the position polynomials (after padding to at least 2)."""
        return int(self.coefficients.shape[1]) - 1

    @property
    def pieces(self) -> int:
        """Number of polynomial pieces, ``len(breaks) - 1``."""
        return int(self.breaks.size) - 1

    @property
    def start(self) -> float:
        """First break [s]."""
        return float(self.breaks[0])

    @property
    def end(self) -> float:
        """Last break [s]: beyond it the last piece extrapolates."""
        return float(self.breaks[-1])

    def check_covers(self, start: float, stop: float) -> None:
        """Raise unless the run's times [``start``, ``stop``] [s] lie within the breaks.

        A stop beyond :attr:`end` by 1e-9 of the span is accepted: a table written at
        ``numpy.arange`` times may end one rounding short of the duration.

        Raises:
            ReferenceDataError: The interval is not covered.
        """
        slack = 1e-9 * (self.end - self.start)
        if start < self.start - slack or stop > self.end + slack:
            raise ReferenceDataError(
                f"The reference covers [{self.start:g}, {self.end:g}] s but the run needs "
                f"[{start:g}, {stop:g}] s: extend the waypoints or table, or shorten the run."
            )

    def sampler(self) -> Callable[[ArrayLike], ReferenceSample]:
        """``t -> ReferenceSample``, for hot loops.

        A time [s] gives fields of shape (n,), and an array of T times (shape (T,) or (T, 1))
        fields of shape (T, n).
        """
        return self._sample

    def __call__(self, t: float) -> ReferenceSample:
        """Sample the reference at time ``t`` [s]."""
        return self._sample(t)

    def table(
        self, t: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Desired positions, velocities and accelerations at many times. Each (len(t), n)."""
        q, v, a = self._sample(np.asarray(t, dtype=float).reshape(-1))
        return q, v, a

    def positions(self, t: ArrayLike) -> NDArray[np.float64]:
        """Desired positions at many times [rad]. Shape (len(t), n)."""
        return self.table(t)[0]

    def __eq__(self, other: object) -> bool:
        """Equal breaks and coefficients."""
        if not isinstance(other, SplineReference):
            return NotImplemented
        return np.array_equal(self.breaks, other.breaks) and np.array_equal(
            self.coefficients, other.coefficients
        )

    def __hash__(self) -> int:
        """Hash of the breaks and coefficients."""
        return hash((self.breaks.tobytes(), self.coefficients.shape, self.coefficients.tobytes()))

    def __repr__(self) -> str:
        """Size and span; the coefficients are too many to print."""
        return (
            f"SplineReference(dof={self.dof}, pieces={self.pieces}, degree={self.degree}, "
            f"start={self.start:g} s, end={self.end:g} s)"
        )

    def kernel_spec(self) -> PiecewisePolynomialSpec:
        """What the kernel samples: the tables (k, count, n) as (k count, n)."""
        return PiecewisePolynomialSpec(
            breaks=self.breaks,
            coefficients=self.coefficients.reshape(-1, self.dof),
            velocity=self.velocity_coefficients.reshape(-1, self.dof),
            acceleration=self.acceleration_coefficients.reshape(-1, self.dof),
            degree=self.degree,
        )


def _derivative(coefficients: NDArray[np.float64]) -> NDArray[np.float64]:
    """Coefficients of the derivative, highest power first. (k, m + 1, n) -> (k, m, n)."""
    degree = coefficients.shape[1] - 1
    powers = np.arange(degree, 0, -1, dtype=float)
    return np.ascontiguousarray(coefficients[:, :-1, :] * powers[None, :, None])


def _piecewise_polynomial(
    break_list: tuple[float, ...],
    breaks: NDArray[np.float64],
    stacked: NDArray[np.float64],
    rows: list[tuple[NDArray[np.float64], ...]],
    t: ArrayLike,
) -> ReferenceSample:
    """``q_d, q_d', q_d''`` of a :class:`SplineReference` at ``t`` [s], by Horner's rule.

    ``stacked[i, j]`` (shape (3, n)) holds the coefficients of power ``degree - j`` on piece ``i``
    of the position, velocity and acceleration; ``rows`` is the same as tuples, for one time. The
    kernel's ``sample_piecewise_polynomial`` does the same operations: ``p = c_0``, then
    ``p = p s + c_j``, with no fused multiply-add.
    """
    times = np.asarray(t, dtype=float)
    last = len(break_list) - 2
    if times.ndim == 0:
        time = float(times)
        # bisect_right is searchsorted(breaks, t, "right"), without numpy's overhead for one time
        i = min(max(bisect_right(break_list, time) - 1, 0), last)
        s = time - break_list[i]
        coefficients = rows[i]
        p = coefficients[0]
        for c in coefficients[1:]:
            p = p * s + c
        return ReferenceSample(p[0], p[1], p[2])
    flat = times.reshape(-1)
    pieces = np.clip(np.searchsorted(breaks, flat, "right") - 1, 0, last)
    s_column = (flat - breaks[pieces])[:, None, None]
    p = stacked[pieces, 0]
    for j in range(1, stacked.shape[1]):
        p = p * s_column + stacked[pieces, j]
    return ReferenceSample(p[:, 0], p[:, 1], p[:, 2])
