"""The hydraulic bench's oil-side parameters as data: fluid, supply and the chambers' port valves.

Units are SI, pressures are gauge. :mod:`.parameters` holds them in
:class:`~.parameters.HydraulicParameters` (and re-exports them); they are read from a TOML file by
:mod:`~nnsmc_pin.plant.hydraulics.parameter_file`.
"""

from __future__ import annotations

from dataclasses import dataclass

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.validation import check_scalar

SUPPLY_MODELS = ("pump", "ideal")
"""Supplies: a fixed-displacement pump with relief valve and accumulator, or a constant pressure."""

ATMOSPHERIC_PRESSURE = 101325.0
"""[Pa] absolute: the gauge pressures' zero (ISO 2533 standard atmosphere)."""


@dataclass(frozen=True)
class FluidParameters:
    """Supply, return and oil.

    Attributes:
        supply_pressure: ``p_s`` [Pa] gauge.
        tank_pressure: ``p_t`` [Pa] gauge, < ``p_s``.
        bulk_modulus: Bulk modulus ``beta`` of the liquid and the hoses, without the entrained air
            [Pa] (:mod:`.chamber`).
        density: Oil density at zero gauge pressure ``rho_0`` [kg/m^3] (mass bookkeeping only).
        air_fraction: Undissolved air ``alpha`` as a volume fraction of the oil at atmospheric
            pressure [-], in [0, 1).
        vapour_pressure: The oil's vapour pressure [Pa] absolute, > 0: a chamber's pressure does
            not fall below it (:mod:`.chamber`).
    """

    supply_pressure: float
    tank_pressure: float
    bulk_modulus: float
    density: float
    air_fraction: float = 0.0
    vapour_pressure: float = 1.0e3

    def __post_init__(self) -> None:
        check_scalar(self.air_fraction, "air_fraction", minimum=0.0, below=1.0)
        check_scalar(self.vapour_pressure, "vapour_pressure", positive=True, unit="Pa")
        if not self.vapour_pressure - ATMOSPHERIC_PRESSURE < self.tank_pressure:
            raise ConfigurationError(
                f"vapour_pressure = {self.vapour_pressure:g} Pa absolute must be below the tank "
                f"pressure ({self.tank_pressure + ATMOSPHERIC_PRESSURE:g} Pa absolute); it is the "
                "oil's vapour pressure, of order 1e3 Pa."
            )


@dataclass(frozen=True)
class SupplyParameters:
    """The hydraulic supply: a fixed-displacement pump, its relief valve and an accumulator.

    The supply relief valve passes the pump's full flow at ``supply_pressure + relief_override``
    and opens at ``supply_pressure`` (the fluid's), so the supply stays between the two while the
    valves draw less than the pump delivers, and falls as the accumulator empties when they draw
    more. ``model = "ideal"`` holds the supply at ``supply_pressure`` whatever the flow.

    Attributes:
        model: ``"pump"`` or ``"ideal"``.
        pump_flow: The pump's delivery [m^3/s].
        relief_override: Pressure rise of the supply relief valve from cracking to the pump's
            full flow [Pa], > 0.
        line_volume: Oil volume of the pressure line between pump and valves [m^3], > 0.
        accumulator_volume: Gas volume of the accumulator at its pre-charge [m^3]; 0: none.
        accumulator_precharge: Its gas pre-charge [Pa] gauge, below the supply pressure.
        accumulator_exponent: Polytropic exponent of its gas, in [1, 1.67]: 1 isothermal, 1.4
            adiabatic nitrogen.
    """

    model: str = "ideal"
    pump_flow: float = 0.0
    relief_override: float = 5.0e5
    line_volume: float = 2.0e-4
    accumulator_volume: float = 0.0
    accumulator_precharge: float = 0.0
    accumulator_exponent: float = 1.4

    def __post_init__(self) -> None:
        if self.model not in SUPPLY_MODELS:
            raise ConfigurationError(
                f"supply model must be one of {list(SUPPLY_MODELS)}, got {self.model!r}."
            )
        if self.model == "pump":
            check_scalar(self.pump_flow, "pump_flow", positive=True, unit="m^3/s")
        check_scalar(self.relief_override, "relief_override", positive=True, unit="Pa")
        check_scalar(self.line_volume, "line_volume", positive=True, unit="m^3")
        check_scalar(self.accumulator_volume, "accumulator_volume", minimum=0.0, unit="m^3")
        check_scalar(self.accumulator_precharge, "accumulator_precharge", minimum=0.0, unit="Pa")
        if not 1.0 <= self.accumulator_exponent <= 1.67:
            raise ConfigurationError(
                f"accumulator_exponent must be in [1, 1.67] (1 isothermal, 1.4 adiabatic "
                f"nitrogen), got {self.accumulator_exponent!r}."
            )


@dataclass(frozen=True)
class PortValveParameters:
    """Each chamber's relief valve to tank and anti-cavitation check valve from tank.

    Both are proportional above their cracking pressure (the usual static characteristic of a
    direct-acting relief or check valve): a relief valve passes ``relief_flow`` at ``relief_pressure
    + relief_override``, a check valve ``check_flow`` at ``check_cracking + check_override`` below
    tank pressure. A zero flow switches the valve off.

    Attributes:
        relief_pressure: The port relief valves' cracking pressure [Pa] gauge.
        relief_override: Their pressure rise to ``relief_flow`` [Pa], > 0.
        relief_flow: Their rated flow [m^3/s]; 0: no port relief valves.
        check_cracking: The check valves' cracking pressure below tank [Pa], >= 0.
        check_override: Their pressure drop beyond cracking to ``check_flow`` [Pa], > 0.
        check_flow: Their rated flow [m^3/s]; 0: no check valves.
    """

    relief_pressure: float = 1.2e7
    relief_override: float = 1.0e6
    relief_flow: float = 0.0
    check_cracking: float = 3.0e4
    check_override: float = 1.0e5
    check_flow: float = 0.0

    def __post_init__(self) -> None:
        for name, positive in (
            ("relief_pressure", True),
            ("relief_override", True),
            ("relief_flow", False),
            ("check_cracking", False),
            ("check_override", True),
            ("check_flow", False),
        ):
            value = getattr(self, name)
            if positive:
                check_scalar(value, name, positive=True)
            else:
                check_scalar(value, name, minimum=0.0)
