"""Joint-space reference trajectories q_d(t), with their first two derivatives.

Two kinds: the paper's sinusoids (:class:`SinusoidalReference`, eq. 44-45) and references as data
(:class:`SplineReference`), a piecewise polynomial built from waypoints, from sampled positions
(with or without velocities and accelerations), or from a table file (:func:`load_reference_table`).
The native kernel's ``trajectory.hpp`` evaluates both with the same floating-point operations.
"""

from __future__ import annotations

import csv
import math
import re
import zipfile
from bisect import bisect_right
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from os import PathLike
from pathlib import Path
from typing import NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BPoly, CubicHermiteSpline, CubicSpline, PPoly

from nnsmc_pin.exceptions import ConfigurationError, ReferenceDataError, ReferenceFileNotFoundError
from nnsmc_pin.validation import finite_array


class ReferenceSample(NamedTuple):
    """Desired position [rad], velocity [rad/s] and acceleration [rad/s^2]. Each shape (n,)."""

    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]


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
class PiecewisePolynomialSpec:
    """The kernel record of a spline reference (``trajectory.hpp``).

    Row ``i count + j`` of each table is power ``degree - j`` of piece ``i``, one column per joint.
    """

    breaks: NDArray[np.float64]
    coefficients: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    degree: int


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
            self.offset, self.amplitude, self.omega, self.phase, self.speed, self.curvature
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
        breaks = _times(self.breaks, "breaks")
        coefficients = _finite(self.coefficients, "coefficients", 3)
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
        t = _times(times, "times")
        q = _samples(positions, "positions", t.size)
        return cls._from_ppoly(lambda: CubicSpline(t, q, axis=0, bc_type="clamped"))

    @classmethod
    def from_waypoints_deg(cls, times: ArrayLike, positions_deg: ArrayLike) -> SplineReference:
        """:meth:`from_waypoints` with positions in [deg], as scenario files write them."""
        t = _times(times, "times")
        return cls.from_waypoints(t, np.deg2rad(_samples(positions_deg, "positions_deg", t.size)))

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
        times = _times(t, "t")
        positions = _samples(q, "q", times.size)
        dof = positions.shape[1]
        if v is None:
            if a is not None:
                raise ReferenceDataError(
                    "Accelerations a were given without velocities v: give v too (the quintic "
                    "Hermite interpolant needs both), or leave a out."
                )
            return cls._from_ppoly(lambda: CubicSpline(times, positions, axis=0))
        velocities = _samples(v, "v", times.size, dof)
        if a is None:
            return cls._from_ppoly(lambda: CubicHermiteSpline(times, positions, velocities, axis=0))
        accelerations = _samples(a, "a", times.size, dof)
        derivatives = np.stack([positions, velocities, accelerations], axis=1)  # (T, 3, n)
        return cls._from_ppoly(
            lambda: PPoly.from_bernstein_basis(BPoly.from_derivatives(times, derivatives))
        )

    @classmethod
    def _from_ppoly(cls, build: Callable[[], PPoly]) -> SplineReference:
        """Our form of the scipy piecewise polynomial ``build()``, its axis 0 along the samples."""
        try:
            poly = build()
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
            self.breaks,
            self.coefficients.reshape(-1, self.dof),
            self.velocity_coefficients.reshape(-1, self.dof),
            self.acceleration_coefficients.reshape(-1, self.dof),
            self.degree,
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


def _finite(value: object, name: str, ndim: int) -> NDArray[np.float64]:
    """``value`` as a finite float array of ``ndim`` dimensions, or a :class:`ReferenceDataError`."""
    try:
        array = np.array(value, dtype=float)  # a copy: the reference freezes its arrays
    except (TypeError, ValueError) as e:
        raise ReferenceDataError(
            f"{name} must be numbers of {ndim} dimension(s), got {_short(value)} ({e})."
        ) from e
    if array.ndim != ndim:
        raise ReferenceDataError(
            f"{name} must have {ndim} dimension(s), got shape {array.shape}: {_short(array)}."
        )
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        index = tuple(int(i) for i in bad[0])
        raise ReferenceDataError(
            f"{name}{list(index)} = {array[index]} is not finite: replace NaN and inf with "
            "measured values, or drop the sample."
        )
    return array


def _times(value: object, name: str) -> NDArray[np.float64]:
    """Sample times [s]: a finite, strictly increasing vector of at least 2 entries."""
    times = _finite(value, name, 1)
    if times.size < 2:
        raise ReferenceDataError(
            f"{name} needs at least 2 samples to interpolate between, got {times.size}: {times}."
        )
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        i = int(np.argmax(steps <= 0.0))
        raise ReferenceDataError(
            f"{name} must increase strictly [s]: {name}[{i + 1}] = {float(times[i + 1])!r} follows "
            f"{name}[{i}] = {float(times[i])!r}. Sort the samples by time and merge repeated times."
        )
    return times


def _samples(value: object, name: str, count: int, dof: int | None = None) -> NDArray[np.float64]:
    """Per-sample joint values: finite, shape (count, n), n >= 1 (or n = ``dof`` if given)."""
    array = _finite(value, name, 2)
    expected = "n" if dof is None else str(dof)
    if array.shape[0] != count or array.shape[1] < 1 or (dof is not None and array.shape[1] != dof):
        raise ReferenceDataError(
            f"{name} must have shape ({count}, {expected}), one row of joint values per time, got "
            f"shape {array.shape}."
        )
    return array


def _short(value: object, length: int = 120) -> str:
    text = repr(value)
    return text if len(text) <= length else text[: length - 3] + "..."


TABLE_KEYS = ("t", "q_d", "v_d", "a_d")
"""The arrays of a ``.npz`` reference table: times, then positions, velocities, accelerations."""


class _TableSamples(NamedTuple):
    """A table's columns, as :meth:`SplineReference.from_samples` takes them (unchecked)."""

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64] | None
    a: NDArray[np.float64] | None


_COLUMN = re.compile(r"^(t|[qva])([1-9][0-9]*)?$")


def load_reference_table(path: str | PathLike[str], dof: int | None = None) -> SplineReference:
    """Read a table of reference samples and interpolate it with :meth:`SplineReference.from_samples`.

    Formats, in radians and seconds (SI inside the library, as a real task logs them):

    - ``.npz`` (``numpy.savez``): arrays ``t`` (T,) [s], ``q_d`` (T, n) [rad], and optionally
      ``v_d`` (T, n) [rad/s] and ``a_d`` (T, n) [rad/s^2].
    - ``.csv``: a header row naming the columns ``t``, ``q1 .. qn``, and optionally
      ``v1 .. vn`` and ``a1 .. an``, in any order; then one row per time. Blank lines and lines
      starting with ``#`` are skipped.

    Velocities and accelerations given are matched exactly at the samples (a quintic Hermite
    interpolant with both, a cubic one with velocities); positions alone get a C2 cubic spline.

    Args:
        path: The file.
        dof: Number of joints the table must have, or None to accept any.

    Raises:
        ReferenceFileNotFoundError: The file does not exist.
        ReferenceDataError: Another extension, an unreadable file, missing or unknown columns or
            arrays, bad samples (see :meth:`SplineReference.from_samples`), or not ``dof`` joints.
    """
    file = Path(path)
    suffix = file.suffix.lower()
    if suffix not in (".npz", ".csv"):
        raise ReferenceDataError(
            f"Reference table {str(file)!r} has the extension {suffix or '(none)'!r}: write it as "
            "a .csv (columns t, q1..qn) or a .npz (arrays t, q_d)."
        )
    if not file.is_file():
        raise ReferenceFileNotFoundError(
            f"Reference table {str(file)!r} does not exist; check the path (a relative path is "
            f"taken from the working directory, {Path.cwd()})."
        )
    samples = _read_npz(file) if suffix == ".npz" else _read_csv(file)
    joints = samples.q.shape[-1] if samples.q.ndim == 2 else None
    if dof is not None and joints is not None and joints != dof:
        raise ReferenceDataError(
            f"Reference table {str(file)!r} gives {joints} joint(s) but the robot has {dof}: "
            f"write one column per joint (q1..q{dof})."
        )
    try:
        return SplineReference.from_samples(*samples)
    except ReferenceDataError as e:
        raise ReferenceDataError(f"Reference table {str(file)!r}: {e}") from e


def _read_npz(file: Path) -> _TableSamples:
    how = "write it with numpy.savez(path, t=..., q_d=...)"
    try:
        archive = np.load(file, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise ReferenceDataError(f"Could not read {str(file)!r} as a .npz archive ({e}); {how}.") from e
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise ReferenceDataError(f"{str(file)!r} holds a single array, not a .npz archive; {how}.")
    with archive:
        unknown = sorted(set(archive.files) - set(TABLE_KEYS))
        missing = [key for key in ("t", "q_d") if key not in archive.files]
        if unknown or missing:
            raise ReferenceDataError(
                f"Reference table {str(file)!r}: "
                + (f"missing array(s) {missing}" if missing else f"unknown array(s) {unknown}")
                + f"; the arrays are t, q_d and optionally v_d, a_d (got {sorted(archive.files)})."
            )
        arrays: dict[str, NDArray[np.generic] | None] = {"v_d": None, "a_d": None}
        for key in archive.files:
            try:
                arrays[key] = archive[key]
            except (OSError, ValueError, zipfile.BadZipFile) as e:
                raise ReferenceDataError(
                    f"Could not read array {key!r} of {str(file)!r} ({e}); {how}."
                ) from e
    return _TableSamples(arrays["t"], arrays["q_d"], arrays["v_d"], arrays["a_d"])  # type: ignore[arg-type]


def _read_csv(file: Path) -> _TableSamples:
    where = f"Reference table {str(file)!r}"
    try:
        text = file.read_text(encoding="utf-8-sig")  # a spreadsheet's byte-order mark is skipped
    except (OSError, UnicodeDecodeError) as e:
        raise ReferenceDataError(f"{where} could not be read as UTF-8 text ({e}).") from e
    lines = [
        (number, line)
        for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not lines:
        raise ReferenceDataError(f"{where} is empty: it needs a header row (t, q1..qn) and samples.")
    rows = list(csv.reader((line for _, line in lines), skipinitialspace=True))
    header = [name.strip() for name in rows[0]]
    columns = _csv_columns(header, where, lines[0][0])
    data = np.empty((len(rows) - 1, len(header)))
    for r, (row, (number, _)) in enumerate(zip(rows[1:], lines[1:])):
        if len(row) != len(header):
            raise ReferenceDataError(
                f"{where}, line {number}: {len(row)} values for {len(header)} columns "
                f"({', '.join(header)})."
            )
        for c, entry in enumerate(row):
            try:
                value = float(entry)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise ReferenceDataError(
                    f"{where}, line {number}, column {header[c]!r}: {entry!r} is not a finite number."
                )
            data[r, c] = value
    signals = {letter: data[:, indices] for letter, indices in columns.items() if letter != "t"}
    return _TableSamples(data[:, columns["t"][0]], signals["q"], signals.get("v"), signals.get("a"))


def _csv_columns(header: list[str], where: str, line: int) -> dict[str, list[int]]:
    """Column indices of ``t`` and of ``q``, ``v``, ``a`` by joint, checked complete."""
    fix = "the columns are t, q1..qn [rad], and optionally v1..vn [rad/s] and a1..an [rad/s^2]"
    repeated = sorted({name for name in header if header.count(name) > 1})
    if repeated:
        raise ReferenceDataError(f"{where}, line {line}: repeated column(s) {repeated}; {fix}.")
    unknown = [
        name
        for name in header
        if (match := _COLUMN.match(name)) is None or (match[1] == "t") != (match[2] is None)
    ]
    if unknown:
        raise ReferenceDataError(f"{where}, line {line}: unknown column(s) {unknown}; {fix}.")
    joints: dict[str, dict[int, int]] = {"q": {}, "v": {}, "a": {}}
    for position, name in enumerate(header):
        if name != "t":
            joints[name[0]][int(name[1:])] = position
    missing = [] if "t" in header else ["t"]
    count = max(joints["q"], default=0)
    if count == 0:
        missing.append("q1")
    for letter, found in joints.items():
        if found or letter == "q":
            missing += [f"{letter}{j}" for j in range(1, count + 1) if j not in found]
            extra = [f"{letter}{j}" for j in sorted(found) if j > count]
            if extra:
                raise ReferenceDataError(
                    f"{where}, line {line}: column(s) {extra} beyond the {count} joint(s) of the "
                    f"positions q1..q{count}; give each signal for the same joints."
                )
    if missing:
        raise ReferenceDataError(f"{where}, line {line}: missing column(s) {missing}; {fix}.")
    columns = {"t": [header.index("t")]}
    for letter, found in joints.items():
        if found:
            columns[letter] = [found[j] for j in range(1, count + 1)]
    return columns


def reference_table(
    reference: Callable[[float], ReferenceSample], times: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Positions, velocities and accelerations of any reference at ``times``. Each (len(t), n).

    Vectorized for :class:`SinusoidalReference` and :class:`SplineReference`; other references are
    sampled one time at a time.
    """
    if isinstance(reference, (SinusoidalReference, SplineReference)):
        return reference.table(times)
    samples = [reference(float(t)) for t in np.asarray(times, dtype=float)]
    q, v, a = (np.array([sample[i] for sample in samples]) for i in range(3))
    return q, v, a
