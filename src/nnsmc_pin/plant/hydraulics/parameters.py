"""The hydraulic bench's parameters as data: servo valve, inner loop, actuators, and the whole set.

The oil side (fluid, supply, port valves) is :mod:`.fluid_parameters`'s, re-exported here. Units
are SI, pressures are gauge. They are read from a TOML file by
:mod:`~nnsmc_pin.plant.hydraulics.parameter_file`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import Enum

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plant.hydraulics.fluid_parameters import (
    ATMOSPHERIC_PRESSURE,
    SUPPLY_MODELS,
    FluidParameters,
    PortValveParameters,
    SupplyParameters,
)
from nnsmc_pin.validation import check_scalar

__all__ = [
    "ATMOSPHERIC_PRESSURE",
    "INNER_LOOP_MODES",
    "SUPPLY_MODELS",
    "ActuatorParameters",
    "FluidParameters",
    "HydraulicParameters",
    "InnerLoopMode",
    "InnerLoopParameters",
    "PortValveParameters",
    "SupplyParameters",
    "ValveParameters",
]

class InnerLoopMode(Enum):
    """The closed set of the inner loop's modes, named as the kernel's ``InnerLoopMode``.

    Each member's value is its name in the parameter files (:data:`INNER_LOOP_MODES`); the copier
    (:mod:`nnsmc_pin.boundary`) moves a member into the kernel's enum by its name.
    """

    TORQUE = "torque"
    DIRECT = "direct"
    VALVE = "valve"


INNER_LOOP_MODES = tuple(mode.value for mode in InnerLoopMode)
"""Inner loops: the force loop with load-velocity compensation, the static flow inverse, or the
valve amplifier of the paper's Section 5 (a static gain, no pressure feedback)."""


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
        underlap: Each metering edge's opening at the centred spool, as a fraction of the full
            opening, in [0, 1); the valve's null leakage (:mod:`.servo_valve`). 0: critically
            centred. Not together with ``overlap``.
        slew_limit: Largest spool velocity [1/s] (fractions of the full opening per second);
            0: no limit.
        hysteresis: Width of the play (backlash) between the command and the spool's target,
            as a fraction of the full opening, in [0, 1); 0: none.
    """

    rated_flow: float
    rated_pressure_drop: float
    natural_frequency: float
    damping: float
    overlap: float
    transition_pressure: float
    underlap: float = 0.0
    slew_limit: float = 0.0
    hysteresis: float = 0.0

    def __post_init__(self) -> None:
        for name, fix in (
            ("underlap", "a few percent at most (0 for a critically centred spool)"),
            ("hysteresis", "a few percent of the rated command (0 for none)"),
        ):
            check_scalar(getattr(self, name), f"valve {name}", minimum=0.0, below=1.0, hint=fix)
        check_scalar(
            self.slew_limit,
            "valve slew_limit",
            minimum=0.0,
            unit="1/s",
            hint="Give the spool's largest velocity, full openings per second, or 0 for no limit.",
        )
        if self.underlap > 0.0 and self.overlap > 0.0:
            raise ConfigurationError(
                f"A valve has either overlap ({self.overlap}) or underlap ({self.underlap}), not "
                "both; set one of them to 0."
            )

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
        seal_coulomb: Coulomb force of the seals ``F_c`` [N or N m] (:mod:`.seal_friction`).
        seal_breakaway: Static (breakaway) force ``F_s`` [N or N m], >= ``seal_coulomb``.
        seal_pressure_coefficient: ``k_p`` [N/Pa or N m/Pa], the seals' force per chamber pressure.
        seal_viscous: Viscous coefficient ``b`` [N s/m or N m s/rad].
        seal_stribeck_velocity: ``v_s`` [m/s or rad/s] of the Stribeck decay, > 0.
        seal_smoothing_velocity: ``v_eps`` [m/s or rad/s] of the sign's tanh, > 0.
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
    seal_coulomb: float = 0.0
    seal_breakaway: float = 0.0
    seal_pressure_coefficient: float = 0.0
    seal_viscous: float = 0.0
    seal_stribeck_velocity: float = 0.01
    seal_smoothing_velocity: float = 0.001

    def __post_init__(self) -> None:
        for name in ("seal_coulomb", "seal_breakaway", "seal_pressure_coefficient", "seal_viscous"):
            check_scalar(getattr(self, name), name, minimum=0.0, hint="Friction only dissipates.")
        for name in ("seal_stribeck_velocity", "seal_smoothing_velocity"):
            check_scalar(getattr(self, name), name, positive=True, unit="m/s or rad/s")
        if self.seal_breakaway < self.seal_coulomb:
            raise ConfigurationError(
                f"seal_breakaway = {self.seal_breakaway} must be at least seal_coulomb = "
                f"{self.seal_coulomb} (the Stribeck force falls from breakaway to Coulomb); set "
                "them equal for no Stribeck effect."
            )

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
        mode: ``"torque"``, ``"direct"`` or ``"valve"``, see :mod:`.inner_loop`.
        force_bandwidth: First-order bandwidth of the closed force loop [Hz].
        flow_feedforward: The valve mode's flow-linearizing feed-forward, on or off.
        rate: The torque loop's sampling rate [Hz]; 0 (the default) runs it continuously, the
            analog amplifier with ideal sensors. A whole multiple of the control rate.
        pressure_noise: The sampled loop's pressure sensors' noise, standard deviation [Pa].
        integral_time: The sampled loop's integral time ``T_i`` [s] (a PI); 0: none.
        noise_seed: The seed of the sensors' noise (:mod:`.sensor_noise`).
    """

    mode: str
    force_bandwidth: float
    flow_feedforward: bool = False
    rate: float = 0.0
    pressure_noise: float = 0.0
    integral_time: float = 0.0
    noise_seed: int = 0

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
        check_scalar(self.rate, "rate", minimum=0.0, unit="Hz", alternative="or 0 for continuous")
        check_scalar(self.pressure_noise, "pressure_noise", minimum=0.0, unit="Pa")
        check_scalar(self.integral_time, "integral_time", minimum=0.0, unit="s")
        check_scalar(self.noise_seed, "noise_seed", integer=True, minimum=0, below=2**31)
        sampled_only = [
            f"{name} = {getattr(self, name)!r}"
            for name in ("pressure_noise", "integral_time")
            if getattr(self, name) > 0.0
        ]
        if sampled_only and (self.rate == 0.0 or self.mode != "torque"):
            raise ConfigurationError(
                f"[inner_loop] {', '.join(sampled_only)} needs the sampled torque loop: set mode = "
                f'"torque" and rate > 0 (got mode = {self.mode!r}, rate = {self.rate!r}).'
            )
        if self.rate > 0.0 and self.mode != "torque":
            raise ConfigurationError(
                f"[inner_loop] rate = {self.rate!r} samples the torque loop; mode = {self.mode!r} "
                'has none. Set rate = 0 or mode = "torque".'
            )


@dataclass(frozen=True)
class HydraulicParameters:
    """Everything hydraulic of the bench.

    Attributes:
        fluid: Supply, return and oil.
        valve: The servo valve of every joint.
        inner_loop: Torque-to-valve loop.
        actuators: One per joint, in joint order.
        supply: The pump, its relief valve and the accumulator; an ideal supply by default.
        port_valves: The chambers' relief and check valves; none by default.
        substeps: Fixed RK4 steps per control period; None (the default) integrates by
            error-controlled Dormand-Prince steps
            (:meth:`~nnsmc_pin.plant.hydraulics.plant.HydraulicPlant.advance`).
        source: The file the parameters came from.
    """

    fluid: FluidParameters
    valve: ValveParameters
    inner_loop: InnerLoopParameters
    actuators: tuple[ActuatorParameters, ...]
    supply: SupplyParameters = field(default_factory=SupplyParameters)
    port_valves: PortValveParameters = field(default_factory=PortValveParameters)
    substeps: int | None = None
    source: str = ""

    def __post_init__(self) -> None:
        supply = self.supply
        if supply.accumulator_volume > 0.0 and not (
            supply.accumulator_precharge < self.fluid.supply_pressure
        ):
            raise ConfigurationError(
                f"accumulator_precharge = {supply.accumulator_precharge:g} Pa must be below the "
                f"supply pressure ({self.fluid.supply_pressure:g} Pa), or the accumulator never "
                "fills; 0.6 to 0.9 of the lowest working pressure is usual."
            )
        if self.substeps is not None:
            check_scalar(
                self.substeps,
                "substeps",
                integer=True,
                minimum=1,
                alternative="or None to choose them",
            )

    def with_supply_pressure(self, pressure: float) -> HydraulicParameters:
        """The same bench at supply pressure ``pressure`` [Pa].

        The accumulator's pre-charge and the port reliefs' setting keep their ratios to it: they are
        chosen from it.
        """
        ratio = pressure / self.fluid.supply_pressure
        return replace(
            self,
            fluid=replace(self.fluid, supply_pressure=pressure),
            supply=replace(self.supply, accumulator_precharge=self.supply.accumulator_precharge * ratio),
            port_valves=replace(
                self.port_valves, relief_pressure=self.port_valves.relief_pressure * ratio
            ),
        )

    def scaled(
        self,
        bulk_modulus: float = 1.0,
        valve_bandwidth: float = 1.0,
        force_bandwidth: float = 1.0,
        supply_pressure: float = 1.0,
    ) -> HydraulicParameters:
        """The same bench with its supply, bulk modulus, valve and force-loop bandwidths scaled.

        A supply scale moves the accumulator's pre-charge and the port reliefs' setting with it
        (:meth:`with_supply_pressure`). The fixed substeps are dropped (None: the error-controlled
        steps), since the scales move the fastest eigenvalue.
        """
        bench = self.with_supply_pressure(self.fluid.supply_pressure * supply_pressure)
        return replace(
            bench,
            fluid=replace(bench.fluid, bulk_modulus=self.fluid.bulk_modulus * bulk_modulus),
            valve=replace(self.valve, natural_frequency=self.valve.natural_frequency * valve_bandwidth),
            inner_loop=replace(
                self.inner_loop, force_bandwidth=self.inner_loop.force_bandwidth * force_bandwidth
            ),
            substeps=None,
        )
