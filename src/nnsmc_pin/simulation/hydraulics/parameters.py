"""The hydraulic bench's parameters: a TOML file validated by :data:`HYDRAULICS_SCHEMA`.

The bundled ``bench.toml`` next to this module holds typical values of a small laboratory hydraulic
arm, each with its source or reasoning in a comment. Geometry is not in it: the joint-3 cylinder's
hinges come from Table 1 (:class:`~nnsmc_pin.model.cylinder.HydraulicCylinder`) and the rotary
actuators' travel from the URDF joint limits. Units are SI, pressures are gauge.

A scenario points to a parameter file and may override single values in its ``[hydraulics]`` table
(:data:`SCENARIO_HYDRAULICS_SCHEMA`).
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.schema import (
    REQUIRED,
    Key,
    OpenTable,
    Source,
    Table,
    Variant,
    choice,
    integer,
    number,
    text,
    validate,
)
from nnsmc_pin.validation import check_scalar

BUNDLED_PARAMETERS = Path(__file__).resolve().parent / "bench.toml"
"""The bundled parameter file of the simulated Section 5 bench."""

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
            (:func:`~nnsmc_pin.simulation.hydraulics.plant.choose_substeps`).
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


_ACTUATOR_COMMON = (
    Key("dead_volume", number(positive=True), REQUIRED, "m^3", "oil volume of a chamber at its end"),
    Key("leakage", number(minimum=0.0), 0.0, "m^3/(s Pa)", "cross-port leakage coefficient"),
    Key("stop_stiffness", number(positive=True), REQUIRED, "N m/rad or N/m", "end-stop stiffness"),
    Key("stop_damping", number(minimum=0.0), 0.0, "N m s/rad or N s/m", "end-stop damping"),
)
_ROTARY = Table(
    (
        Key("kind", choice("rotary", "cylinder"), "rotary", doc="actuator kind"),
        Key("displacement", number(positive=True), REQUIRED, "m^3/rad", "displacement D"),
        *_ACTUATOR_COMMON,
    ),
    "A rotary actuator: torque `D (p_a - p_b)`, flow `D q'`; travel = the URDF joint range.",
)
_CYLINDER = Table(
    (
        Key("kind", choice("rotary", "cylinder"), "cylinder", doc="actuator kind"),
        Key("bore_diameter", number(positive=True), REQUIRED, "m", "piston bore"),
        Key("rod_diameter", number(minimum=0.0), REQUIRED, "m", "rod, smaller than the bore"),
        *_ACTUATOR_COMMON,
        Key("stop_margin", number(minimum=0.0), 0.0, "m", "stops inside the stroke of eq. (3)"),
    ),
    "The joint-3 cylinder of eq. (3)-(6); its hinges come from Table 1.",
)

HYDRAULICS_SCHEMA = Table(
    (
        Key(
            "fluid",
            Table(
                (
                    Key("supply_pressure", number(positive=True), REQUIRED, "Pa", "p_s, gauge"),
                    Key("tank_pressure", number(minimum=0.0), 0.0, "Pa", "p_t, gauge"),
                    Key("bulk_modulus", number(positive=True), REQUIRED, "Pa", "effective, constant"),
                    Key("density", number(positive=True), 870.0, "kg/m^3", "oil density"),
                ),
                "Supply, return and oil.",
            ),
            REQUIRED,
        ),
        Key(
            "valve",
            Table(
                (
                    Key("rated_flow", number(positive=True), REQUIRED, "m^3/s", "Q_n"),
                    Key("rated_pressure_drop", number(positive=True), REQUIRED, "Pa", "per edge"),
                    Key("natural_frequency", number(positive=True), REQUIRED, "Hz", "spool"),
                    Key("damping", number(positive=True), REQUIRED, doc="spool damping ratio"),
                    Key("overlap", number(minimum=0.0), 0.0, doc="dead band, fraction of opening"),
                    Key("transition_pressure", number(positive=True), 1.0e5, "Pa", "laminar below"),
                ),
                "The servo valve of every joint.",
            ),
            REQUIRED,
        ),
        Key(
            "inner_loop",
            Table(
                (
                    Key("mode", choice(*INNER_LOOP_MODES), "torque", doc="torque loop or direct"),
                    Key("force_bandwidth", number(positive=True), 20.0, "Hz", "closed force loop"),
                ),
                "From the torque command to the valve command.",
            ),
            {},
        ),
        Key(
            "actuators",
            OpenTable(
                Variant("kind", {"rotary": _ROTARY, "cylinder": _CYLINDER}, "rotary"),  # type: ignore[arg-type]
                describe="joint (joint1, joint2, ...)",
                doc="One actuator per joint, `[actuators.jointN]`.",
            ),
            REQUIRED,
        ),
        Key("substeps", integer(1), None, doc="RK4 steps per control period", default_doc="auto"),
    ),
    "The hydraulic bench's parameters.",
)
"""The parameter file's format."""

SCENARIO_HYDRAULICS_SCHEMA = Table(
    (
        Key(
            "parameters",
            text(),
            "bench",
            doc="`bench` (bundled) or a parameter TOML path, relative to the scenario file",
        ),
        Key("supply_pressure", number(positive=True), None, "Pa", "override p_s"),
        Key("bulk_modulus", number(positive=True), None, "Pa", "override beta"),
        Key("valve_frequency", number(positive=True), None, "Hz", "override the spool frequency"),
        Key("force_bandwidth", number(positive=True), None, "Hz", "override the force loop's"),
        Key("inner_loop", choice(*INNER_LOOP_MODES), None, doc="override the inner loop's mode"),
        Key("substeps", integer(1), None, doc="override the RK4 steps per control period"),
    ),
    "The hydraulic plant: valves, chambers and actuators in place of torque sources.",
)
"""The scenario's ``[hydraulics]`` table."""


def load_hydraulic_parameters(path: str | os.PathLike[str] | None = None) -> HydraulicParameters:
    """Read and validate a parameter TOML; the bundled ``bench.toml`` when None or ``"bench"``.

    Raises:
        SchemaError: An unknown, missing or invalid entry, with its file and line.
        ConfigurationError: An unreadable file, joints not numbered 1..n, or a rod not smaller
            than its bore.
    """
    file = BUNDLED_PARAMETERS if path is None or str(path) == "bench" else Path(path)
    try:
        body = file.read_text(encoding="utf-8")
        data = tomllib.loads(body)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError) as e:
        raise ConfigurationError(
            f"{file}: not a readable hydraulic parameter TOML: {e}. Pass 'bench' for the bundled "
            "parameters or the path of a file in that format."
        ) from e
    values = validate(data, HYDRAULICS_SCHEMA, Source(file, body))
    return parameters_from_values(values, str(file))


def parameters_from_values(values: dict[str, Any], source: str = "") -> HydraulicParameters:
    """:class:`HydraulicParameters` from a table validated against :data:`HYDRAULICS_SCHEMA`."""
    tables = values["actuators"]
    names = [f"joint{i + 1}" for i in range(len(tables))]
    if sorted(tables) != sorted(names):
        raise ConfigurationError(
            f"{source}: the actuator tables must be named joint1 .. joint{len(tables)}, got "
            f"{sorted(tables)}."
        )
    actuators = []
    for name in names:
        table = tables[name]
        if table["kind"] == "cylinder" and not table["rod_diameter"] < table["bore_diameter"]:
            raise ConfigurationError(
                f"{source}: [actuators.{name}] rod_diameter = {table['rod_diameter']} m must be "
                f"smaller than bore_diameter = {table['bore_diameter']} m."
            )
        actuators.append(
            ActuatorParameters(
                kind=table["kind"],
                displacement=table.get("displacement", 0.0),
                bore_diameter=table.get("bore_diameter", 0.0),
                rod_diameter=table.get("rod_diameter", 0.0),
                dead_volume=table["dead_volume"],
                leakage=table["leakage"],
                stop_stiffness=table["stop_stiffness"],
                stop_damping=table["stop_damping"],
                stop_margin=table.get("stop_margin", 0.0),
            )
        )
    fluid = FluidParameters(**values["fluid"])
    if not fluid.tank_pressure < fluid.supply_pressure:
        raise ConfigurationError(
            f"{source}: tank_pressure = {fluid.tank_pressure} Pa must be below supply_pressure = "
            f"{fluid.supply_pressure} Pa."
        )
    valve = ValveParameters(**values["valve"])
    if not valve.overlap < 1.0:
        raise ConfigurationError(f"{source}: valve overlap {valve.overlap} must be below 1.")
    return HydraulicParameters(
        fluid=fluid,
        valve=valve,
        inner_loop=InnerLoopParameters(**values["inner_loop"]),
        actuators=tuple(actuators),
        substeps=values["substeps"],
        source=source,
    )


def scenario_parameters(values: dict[str, Any], scenario_file: Path) -> HydraulicParameters:
    """The parameters of a scenario's validated ``[hydraulics]`` table, overrides applied."""
    name = values["parameters"]
    path: str | Path = name
    if name != "bench" and not Path(name).is_absolute():
        path = scenario_file.parent / name
    parameters = load_hydraulic_parameters(path)
    fluid, valve, loop = parameters.fluid, parameters.valve, parameters.inner_loop
    if values["supply_pressure"] is not None:
        fluid = replace(fluid, supply_pressure=values["supply_pressure"])
    if values["bulk_modulus"] is not None:
        fluid = replace(fluid, bulk_modulus=values["bulk_modulus"])
    if values["valve_frequency"] is not None:
        valve = replace(valve, natural_frequency=values["valve_frequency"])
    if values["force_bandwidth"] is not None:
        loop = replace(loop, force_bandwidth=values["force_bandwidth"])
    if values["inner_loop"] is not None:
        loop = replace(loop, mode=values["inner_loop"])
    substeps = parameters.substeps if values["substeps"] is None else values["substeps"]
    return replace(parameters, fluid=fluid, valve=valve, inner_loop=loop, substeps=substeps)
