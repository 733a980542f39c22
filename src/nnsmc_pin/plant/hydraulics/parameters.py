"""The hydraulic bench's parameters as data: fluid, servo valve, inner loop and actuators.

Units are SI, pressures are gauge. They are read from a TOML file by
:mod:`~nnsmc_pin.plant.hydraulics.parameter_file`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.validation import check_scalar

INNER_LOOP_MODES = ("torque", "direct")
"""Inner loops: the force loop with load-velocity compensation, or the static flow inverse."""


@dataclass(frozen=True)
class FluidParameters:
    """Supply, return and oil.

    Attributes:
        supply_pressure: ``p_s`` [Pa] gauge.
        tank_pressure: ``p_t`` [Pa] gauge, < ``p_s``.
        bulk_modulus: Effective bulk modulus ``beta`` [Pa], constant (not pressure dependent).
        density: Oil density at zero gauge pressure ``rho_0`` [kg/m^3] (mass bookkeeping only).
    """

    supply_pressure: float
    tank_pressure: float
    bulk_modulus: float
    density: float


@dataclass(frozen=True)
class ValveParameters:
    """One 4-way critically centred servo valve (the same type on every joint).

    Attributes:
        rated_flow: ``Q_n`` [m^3/s] at full opening and ``rated_pressure_drop`` per edge.
        rated_pressure_drop: ``dp_n`` [Pa] per metering edge.
        natural_frequency: Spool natural frequency [Hz].
        damping: Spool damping ratio [-].
        overlap: Spool overlap (dead band) as a fraction of the full opening, in [0, 1).
        transition_pressure: Pressure drop of the laminar-turbulent transition [Pa], > 0.
    """

    rated_flow: float
    rated_pressure_drop: float
    natural_frequency: float
    damping: float
    overlap: float
    transition_pressure: float

    @property
    def flow_coefficient(self) -> float:
        """``k_v = Q_n / sqrt(dp_n)`` [m^3/(s sqrt(Pa))], from the rated point (Merritt 1967)."""
        return self.rated_flow / math.sqrt(self.rated_pressure_drop)

    @property
    def omega(self) -> float:
        """Spool natural frequency [rad/s]."""
        return 2.0 * math.pi * self.natural_frequency


@dataclass(frozen=True)
class ActuatorParameters:
    """One joint's actuator: a rotary drive or the joint-3 cylinder.

    Attributes:
        kind: ``"rotary"`` (torque ``D (p_a - p_b)``) or ``"cylinder"`` (eq. 3-6).
        displacement: Rotary displacement ``D`` [m^3/rad]; 0 for a cylinder.
        bore_diameter: Cylinder bore [m]; 0 for a rotary drive.
        rod_diameter: Cylinder rod [m], < bore; 0 for a rotary drive.
        dead_volume: Oil volume of each chamber at its end of travel, ports and hoses [m^3].
        leakage: Cross-port (internal) leakage coefficient ``C_l`` [m^3/(s Pa)].
        stop_stiffness: End-stop stiffness [N m/rad] (rotary) or [N/m] (cylinder).
        stop_damping: End-stop damping [N m s/rad] or [N s/m].
        stop_margin: Cylinder stops this far inside the geometric stroke [m]; 0 for rotary.
    """

    kind: str
    displacement: float
    bore_diameter: float
    rod_diameter: float
    dead_volume: float
    leakage: float
    stop_stiffness: float
    stop_damping: float
    stop_margin: float = 0.0

    @property
    def areas(self) -> tuple[float, float]:
        """``(A_a, A_b)``: [m^3/rad] for a rotary drive (both ``D``), [m^2] for a cylinder."""
        if self.kind == "rotary":
            return self.displacement, self.displacement
        bore = math.pi * self.bore_diameter**2 / 4.0
        return bore, bore - math.pi * self.rod_diameter**2 / 4.0


@dataclass(frozen=True)
class InnerLoopParameters:
    """The loop from a joint-torque command to a valve command.

    Attributes:
        mode: ``"torque"`` or ``"direct"``, see :mod:`.inner_loop`.
        force_bandwidth: First-order bandwidth of the closed force loop [Hz].
    """

    mode: str
    force_bandwidth: float

    def __post_init__(self) -> None:
        if self.mode not in INNER_LOOP_MODES:
            raise ConfigurationError(
                f"inner_loop mode must be one of {list(INNER_LOOP_MODES)}, got {self.mode!r}."
            )
        check_scalar(
            self.force_bandwidth,
            "force_bandwidth",
            positive=True,
            unit="Hz",
            what="a finite number > 0",
        )


@dataclass(frozen=True)
class HydraulicParameters:
    """Everything hydraulic of the bench.

    Attributes:
        fluid: Supply, return and oil.
        valve: The servo valve of every joint.
        inner_loop: Torque-to-valve loop.
        actuators: One per joint, in joint order.
        substeps: RK4 steps per control period; None chooses them from the fastest eigenvalue
            (:func:`~nnsmc_pin.plant.hydraulics.plant.choose_substeps`).
        source: The file the parameters came from.
    """

    fluid: FluidParameters
    valve: ValveParameters
    inner_loop: InnerLoopParameters
    actuators: tuple[ActuatorParameters, ...]
    substeps: int | None = None
    source: str = ""

    def __post_init__(self) -> None:
        if self.substeps is not None:
            check_scalar(
                self.substeps,
                "substeps",
                integer=True,
                minimum=1,
                alternative="or None to choose them",
            )

    def scaled(
        self,
        bulk_modulus: float = 1.0,
        valve_bandwidth: float = 1.0,
        force_bandwidth: float = 1.0,
        supply_pressure: float = 1.0,
    ) -> HydraulicParameters:
        """The same bench with its supply, bulk modulus, valve and force-loop bandwidths scaled.

        The substeps are chosen again (None), since the scales move the fastest eigenvalue.
        """
        return replace(
            self,
            fluid=replace(
                self.fluid,
                bulk_modulus=self.fluid.bulk_modulus * bulk_modulus,
                supply_pressure=self.fluid.supply_pressure * supply_pressure,
            ),
            valve=replace(self.valve, natural_frequency=self.valve.natural_frequency * valve_bandwidth),
            inner_loop=replace(
                self.inner_loop, force_bandwidth=self.inner_loop.force_bandwidth * force_bandwidth
            ),
            substeps=None,
        )
