"""One run of a sweep: a controller at one point of the grid, with its stable id."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from nnsmc_pin.sweep.axes import AXES
from nnsmc_pin.sweep.run_identity import digest, identity_fields


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: a controller at one point of the grid.

    Attributes:
        controller: Label of the controller entry.
        payload_mass: Payload after the step [kg].
        payload_step_time: Time of the payload step [s]; 0 for a constant payload.
        mass_scale: Nominal-model mass (and inertia) factor [-].
        length_scale: Nominal-model link-length factor [-].
        friction_scale: Factor on the plant's friction coefficients [-].
        position_noise: Encoder position noise standard deviation [rad].
        replicate: Index of the noise realization, ``0 .. repeats - 1``.
        seed: Noise seed (0 for a run without noise).
        context: Digest of the sweep's context (scenario, duration, gains, measurement options).
        supply_pressure_scale: Factor on the hydraulic supply pressure [-].
        bulk_modulus_scale: Factor on the hydraulic bulk modulus [-].
        valve_bandwidth_scale: Factor on the servo valves' natural frequency [-].
    """

    controller: str
    payload_mass: float
    payload_step_time: float
    mass_scale: float
    length_scale: float
    friction_scale: float
    position_noise: float
    replicate: int
    seed: int
    context: str
    # Defaults, after the other fields: records saved before these axes existed still load.
    supply_pressure_scale: float = 1.0
    bulk_modulus_scale: float = 1.0
    valve_bandwidth_scale: float = 1.0

    @property
    def run_id(self) -> str:
        """Stable 16-hex-digit id: a SHA-256 of every field (the hydraulic factors unless 1)."""
        return digest(identity_fields(dataclasses.asdict(self)))

    @property
    def point(self) -> tuple[object, ...]:
        """The grid point without the controller: runs of one point are compared head to head."""
        return tuple(getattr(self, name) for name in AXES) + (self.replicate,)

    def parameters(self) -> dict[str, object]:
        """The swept parameters as a dictionary (the run's columns of the table)."""
        return {name: getattr(self, name) for name in ("controller", *AXES, "replicate", "seed")}
