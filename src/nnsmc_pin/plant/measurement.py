"""What the controller sees: encoder quantization, finite-difference velocity and noise.

Off by default (``measurement=None``: the controller reads the true state). The paper's test bench
uses E40H6-5000 incremental encoders, 5000 pulses per revolution; read in x4 quadrature that is
20000 counts per revolution, a resolution of ``2 pi / 20000 = 3.14e-4 rad`` (0.018 deg).

At each control sample ``k`` (period ``Ts``):

1. ``q_m,k = delta round(q_k / delta) + n_k``, with ``delta = 2 pi / counts_per_rev`` [rad] and
   ``n_k ~ N(0, position_noise^2)`` [rad];
2. ``w_k = (q_m,k - q_m,k-1) / Ts`` (backward difference; ``w_0 = 0``, the first sample has no
   predecessor);
3. optionally a first-order low-pass ``v_m,k = v_m,k-1 + beta (w_k - v_m,k-1)`` with
   ``beta = 1 - exp(-2 pi f_c Ts)`` for a cut-off ``f_c`` [Hz]; otherwise ``v_m,k = w_k``;
4. plus ``N(0, velocity_noise^2)`` [rad/s].

Note the velocity resolution this implies without filtering: ``delta / Ts = 0.31 rad/s`` at 1 kHz,
the size of joint 1's whole reference velocity on trajectory (44).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.schema import Key, Source, Table, integer, number, validate
from nnsmc_pin.validation import check_scalar

Vector = NDArray[np.float64]

PAPER_ENCODER_COUNTS = 4 * 5000
"""Counts per revolution of the paper's 5000-pulse encoders read in x4 quadrature."""


@dataclass(frozen=True)
class MeasurementSpec:
    """The kernel record of the encoder model over one run (``measurement.hpp``).

    The count [rad] (0 for none), the filter's beta, and the noise tables (steps, nv) or None.
    """

    resolution: float
    beta: float
    position_noise: Vector | None
    velocity_noise: Vector | None


@dataclass(frozen=True)
class MeasurementModel:
    """Sensor model of the joint encoders. Every joint is assumed revolute.

    Attributes:
        counts_per_rev: Encoder counts per revolution; None for no quantization.
        position_noise: Standard deviation of additive position noise [rad], >= 0.
        velocity_noise: Standard deviation of additive velocity noise [rad/s], >= 0.
        velocity_cutoff: Cut-off of the first-order velocity filter [Hz]; None for none.
        seed: Seed of the noise generator; runs with the same seed are identical.
    """

    counts_per_rev: float | None = PAPER_ENCODER_COUNTS
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    velocity_cutoff: float | None = None
    seed: int | None = 0

    def __post_init__(self) -> None:
        if self.counts_per_rev is not None:
            check_scalar(
                self.counts_per_rev,
                "counts_per_rev",
                positive=True,
                what="a positive number",
                alternative="or None",
            )
        for name in ("position_noise", "velocity_noise"):
            check_scalar(getattr(self, name), name, minimum=0.0)
        if self.velocity_cutoff is not None:
            check_scalar(
                self.velocity_cutoff,
                "velocity_cutoff",
                positive=True,
                unit="Hz",
                what="a positive frequency",
                alternative="or None",
            )

    @property
    def resolution(self) -> float:
        """Quantization step [rad]; 0 without quantization."""
        return 0.0 if self.counts_per_rev is None else 2.0 * math.pi / self.counts_per_rev

    def quantize(self, q: Vector) -> Vector:
        """Encoder reading of positions ``q`` [rad], rounded to the nearest count. Same shape."""
        step = self.resolution
        q = np.asarray(q, dtype=float)
        return q.copy() if step == 0.0 else step * np.round(q / step)

    def filter_factor(self, dt: float) -> float:
        """The velocity filter's beta for a sample period ``dt`` [s]; 1 without a cut-off (step 3)."""
        if self.velocity_cutoff is None:
            return 1.0
        return 1.0 - math.exp(-2.0 * math.pi * self.velocity_cutoff * dt)

    def noise_tables(self, steps: int, nv: int) -> tuple[Vector | None, Vector | None]:
        """The position [rad] and velocity [rad/s] noise of ``steps`` samples, each (steps, nv).

        Drawn from a generator seeded as a fresh :class:`Sensor`'s, in the Sensor's order (per
        sample the positions, then the velocities), so they are the samples that sensor adds;
        None where that noise is off. The native engine takes its noise from here.
        """
        rng = np.random.default_rng(self.seed)
        widths = [nv if self.position_noise > 0.0 else 0, nv if self.velocity_noise > 0.0 else 0]
        if not any(widths):
            return None, None
        draws = rng.standard_normal((steps, sum(widths)))
        position = self.position_noise * draws[:, : widths[0]] if widths[0] else None
        velocity = self.velocity_noise * draws[:, widths[0] :] if widths[1] else None
        return position, velocity

    def sensor(self, dt: float, nv: int) -> Sensor:
        """A fresh stateful sensor sampled every ``dt`` [s] for ``nv`` joints."""
        return Sensor(self, dt, nv)

    def kernel_spec(self, dt: float, steps: int, nv: int) -> MeasurementSpec:
        """What the kernel's ``measurement.hpp`` reads over ``steps`` samples of ``dt`` [s]."""
        position_noise, velocity_noise = self.noise_tables(steps, nv)
        return MeasurementSpec(
            resolution=self.resolution,
            beta=self.filter_factor(dt),
            position_noise=position_noise,
            velocity_noise=velocity_noise,
        )


class Sensor:
    """The running state of a :class:`MeasurementModel`: last reading, filter, noise generator."""

    def __init__(self, model: MeasurementModel, dt: float, nv: int):
        if not (math.isfinite(dt) and dt > 0.0):
            raise ConfigurationError(f"Sensor period dt must be > 0 [s], got {dt!r}.")
        self.model = model
        self.dt = float(dt)
        self.nv = nv
        self.filter_factor = model.filter_factor(dt)
        """beta of the velocity filter, step 3 of the module docstring."""
        self._rng = np.random.default_rng(model.seed)
        self._q_prev: Vector | None = None
        self._v_filtered = np.zeros(nv)

    def measure(self, q: Vector) -> tuple[Vector, Vector]:
        """Measured position [rad] and velocity [rad/s] for the true position ``q``. Shape (nv,)."""
        model = self.model
        q_meas = model.quantize(q)
        if model.position_noise > 0.0:
            q_meas += self._rng.normal(0.0, model.position_noise, self.nv)
        if self._q_prev is None:
            difference = np.zeros(self.nv)
        else:
            difference = (q_meas - self._q_prev) / self.dt
        self._q_prev = q_meas
        self._v_filtered = self._v_filtered + self.filter_factor * (difference - self._v_filtered)
        v_meas = self._v_filtered.copy()
        if model.velocity_noise > 0.0:
            v_meas += self._rng.normal(0.0, model.velocity_noise, self.nv)
        return q_meas, v_meas


MEASUREMENT_SCHEMA = Table(
    (
        Key(
            "counts_per_rev",
            number(positive=True),
            PAPER_ENCODER_COUNTS,
            doc="encoder counts per revolution",
        ),
        Key("position_noise", number(minimum=0.0), 0.0, "rad", "std of additive position noise"),
        Key("velocity_noise", number(minimum=0.0), 0.0, "rad/s", "std of additive velocity noise"),
        Key(
            "velocity_cutoff",
            number(positive=True),
            None,
            "Hz",
            "first-order velocity filter cut-off",
            "no filter",
        ),
        Key("seed", integer(0), 0, doc="seed of the noise generator"),
    ),
    "The encoder model; present means the controller reads encoders, not the true state.",
)
"""The ``[measurement]`` table: the keys of :class:`MeasurementModel`."""


def measurement_from_table(
    table: Mapping[str, object], source: Source | None = None
) -> MeasurementModel:
    """Build a :class:`MeasurementModel` from a scenario's ``[measurement]`` table.

    Raises:
        SchemaError: Unknown key or invalid value.
    """
    return MeasurementModel(**validate(table, MEASUREMENT_SCHEMA, source, ("measurement",)))
