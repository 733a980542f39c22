"""The hydraulic bench's parameter file: its schema :data:`HYDRAULICS_SCHEMA`, and reading it.

The bundled ``bench.toml`` next to this module holds typical values of a small laboratory hydraulic
arm, each with its source or reasoning in a comment. Geometry is not in it: the joint-3 cylinder's
hinges come from Table 1 (:class:`~nnsmc_pin.model.cylinder.HydraulicCylinder`) and the rotary
actuators' travel from the URDF joint limits. Units are SI, pressures are gauge.

A scenario points to a parameter file and may override single values in its ``[hydraulics]`` table
(:data:`SCENARIO_HYDRAULICS_SCHEMA`).
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path
from typing import Any

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plant.hydraulics.parameters import (
    INNER_LOOP_MODES,
    SUPPLY_MODELS,
    ActuatorParameters,
    FluidParameters,
    HydraulicParameters,
    InnerLoopParameters,
    PortValveParameters,
    SupplyParameters,
    ValveParameters,
)
from nnsmc_pin.plant.hydraulics.stepping import MAX_STEPS
from nnsmc_pin.schema import (
    REQUIRED,
    Key,
    OpenTable,
    Table,
    Variant,
    choice,
    flag,
    integer,
    number,
    read_toml_file,
    text,
    validate,
)

BUNDLED_PARAMETERS = Path(__file__).resolve().parent / "bench.toml"
"""The bundled parameter file of the simulated Section 5 bench."""


_ACTUATOR_COMMON = (
    Key("dead_volume", number(positive=True), REQUIRED, "m^3", "oil volume of a chamber at its end"),
    Key("leakage", number(minimum=0.0), 0.0, "m^3/(s Pa)", "cross-port leakage coefficient"),
    Key("stop_stiffness", number(positive=True), REQUIRED, "N m/rad or N/m", "end-stop stiffness"),
    Key("stop_damping", number(minimum=0.0), 0.0, "N m s/rad or N s/m", "end-stop damping"),
    Key("seal_coulomb", number(minimum=0.0), 0.0, "N or N m", "seal Coulomb friction F_c"),
    Key("seal_breakaway", number(minimum=0.0), 0.0, "N or N m", "seal breakaway F_s >= F_c"),
    Key(
        "seal_pressure_coefficient",
        number(minimum=0.0),
        0.0,
        "N/Pa or N m/Pa",
        "seal friction per chamber pressure k_p",
    ),
    Key("seal_viscous", number(minimum=0.0), 0.0, "N s/m or N m s/rad", "seal viscous b"),
    Key("seal_stribeck_velocity", number(positive=True), 0.01, "m/s or rad/s", "Stribeck v_s"),
    Key("seal_smoothing_velocity", number(positive=True), 0.001, "m/s or rad/s", "sign's tanh"),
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
                    Key("bulk_modulus", number(positive=True), REQUIRED, "Pa", "liquid and hoses"),
                    Key("density", number(positive=True), 870.0, "kg/m^3", "oil density"),
                    Key("air_fraction", number(minimum=0.0), 0.0, doc="free air at 1 atm, < 1"),
                    Key("vapour_pressure", number(positive=True), 1.0e3, "Pa", "absolute"),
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
                    Key("underlap", number(minimum=0.0), 0.0, doc="null leakage, each edge, < 1"),
                    Key("slew_limit", number(minimum=0.0), 0.0, "1/s", "largest spool speed, 0: none"),
                    Key("hysteresis", number(minimum=0.0), 0.0, doc="play width of the command, < 1"),
                ),
                "The servo valve of every joint.",
            ),
            REQUIRED,
        ),
        Key(
            "inner_loop",
            Table(
                (
                    Key("mode", choice(*INNER_LOOP_MODES), "torque", doc="torque loop, direct or valve"),
                    Key("force_bandwidth", number(positive=True), 20.0, "Hz", "closed force loop"),
                    Key("flow_feedforward", flag(), False, doc="valve mode's flow feed-forward"),
                    Key("rate", number(minimum=0.0), 0.0, "Hz", "torque loop's sampling; 0: analog"),
                    Key("pressure_noise", number(minimum=0.0), 0.0, "Pa", "sensors' noise, std"),
                    Key("integral_time", number(minimum=0.0), 0.0, "s", "PI's T_i; 0: P only"),
                    Key("noise_seed", integer(0, 2**31 - 1), 0, doc="the sensors' noise seed"),
                ),
                "From the torque command to the valve command.",
            ),
            {},
        ),
        Key(
            "supply",
            Table(
                (
                    Key("model", choice(*SUPPLY_MODELS), "ideal", doc="pump or constant pressure"),
                    Key("pump_flow", number(minimum=0.0), 0.0, "m^3/s", "fixed displacement"),
                    Key("relief_override", number(positive=True), 5.0e5, "Pa", "to full flow"),
                    Key("line_volume", number(positive=True), 2.0e-4, "m^3", "pressure line"),
                    Key("accumulator_volume", number(minimum=0.0), 0.0, "m^3", "gas; 0: none"),
                    Key("accumulator_precharge", number(minimum=0.0), 0.0, "Pa", "gauge"),
                    Key("accumulator_exponent", number(minimum=1.0), 1.4, doc="polytropic"),
                ),
                "The pump, its relief valve and the accumulator.",
            ),
            {},
        ),
        Key(
            "port_valves",
            Table(
                (
                    Key("relief_pressure", number(positive=True), 1.2e7, "Pa", "cracking, gauge"),
                    Key("relief_override", number(positive=True), 1.0e6, "Pa", "to rated flow"),
                    Key("relief_flow", number(minimum=0.0), 0.0, "m^3/s", "rated; 0: none"),
                    Key("check_cracking", number(minimum=0.0), 3.0e4, "Pa", "below tank"),
                    Key("check_override", number(positive=True), 1.0e5, "Pa", "to rated flow"),
                    Key("check_flow", number(minimum=0.0), 0.0, "m^3/s", "rated; 0: none"),
                ),
                "Each chamber's relief valve to tank and check valve from tank.",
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
        Key(
            "substeps",
            integer(1),
            None,
            doc="fixed RK4 steps per control period",
            default_doc="error-controlled steps",
        ),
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
        Key("supply_pressure", number(positive=True), None, "Pa", "override p_s, reliefs follow"),
        Key("bulk_modulus", number(positive=True), None, "Pa", "override beta"),
        Key("valve_frequency", number(positive=True), None, "Hz", "override the spool frequency"),
        Key("force_bandwidth", number(positive=True), None, "Hz", "override the force loop's"),
        Key("inner_loop", choice(*INNER_LOOP_MODES), None, doc="override the inner loop's mode"),
        Key(
            "substeps",
            integer(1),
            None,
            doc=f"fix the RK4 steps per control period (at most {MAX_STEPS}, as the error-controlled "
            "steps)",
            default_doc="the file's; dropped when a key above is set",
        ),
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
        data, source = read_toml_file(file, "hydraulic parameter file")
    except ConfigurationError as e:
        raise ConfigurationError(
            f"{e} Pass 'bench' for the bundled parameters or the path of a file in that format."
        ) from e
    values = validate(data, HYDRAULICS_SCHEMA, source)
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
        try:
            actuator = ActuatorParameters(
                kind=table["kind"],
                displacement=table.get("displacement", 0.0),
                bore_diameter=table.get("bore_diameter", 0.0),
                rod_diameter=table.get("rod_diameter", 0.0),
                dead_volume=table["dead_volume"],
                leakage=table["leakage"],
                stop_stiffness=table["stop_stiffness"],
                stop_damping=table["stop_damping"],
                stop_margin=table.get("stop_margin", 0.0),
                **{key: value for key, value in table.items() if key.startswith("seal_")},
            )
        except ConfigurationError as e:
            raise ConfigurationError(f"{source}: [actuators.{name}] {e}") from e
        actuators.append(actuator)
    fluid = FluidParameters(**values["fluid"])
    if not fluid.tank_pressure < fluid.supply_pressure:
        raise ConfigurationError(
            f"{source}: tank_pressure = {fluid.tank_pressure} Pa must be below supply_pressure = "
            f"{fluid.supply_pressure} Pa."
        )
    try:
        valve = ValveParameters(**values["valve"])
    except ConfigurationError as e:
        raise ConfigurationError(f"{source}: [valve] {e}") from e
    if not valve.overlap < 1.0:
        raise ConfigurationError(f"{source}: valve overlap {valve.overlap} must be below 1.")
    return HydraulicParameters(
        fluid=fluid,
        valve=valve,
        inner_loop=InnerLoopParameters(**values["inner_loop"]),
        actuators=tuple(actuators),
        supply=SupplyParameters(**values["supply"]),
        port_valves=PortValveParameters(**values["port_valves"]),
        substeps=values["substeps"],
        source=source,
    )


OVERRIDES = ("supply_pressure", "bulk_modulus", "valve_frequency", "force_bandwidth", "inner_loop")
"""The ``[hydraulics]`` keys that change the parameter file's bench."""


def overridden(values: dict[str, Any]) -> tuple[str, ...]:
    """The :data:`OVERRIDES` a validated ``[hydraulics]`` table sets."""
    return tuple(key for key in OVERRIDES if values[key] is not None)


def scenario_parameters(values: dict[str, Any], scenario_file: Path) -> HydraulicParameters:
    """The parameters of a scenario's validated ``[hydraulics]`` table, overrides applied.

    An override moves the bench's fastest mode, so the parameter file's fixed ``substeps`` (chosen
    for its own bench) are dropped and the error-controlled steps run, as a sweep's hydraulic axes
    do (:meth:`HydraulicParameters.scaled`); the table's own ``substeps`` still fixes them.
    """
    name = values["parameters"]
    path: str | Path = name
    if name != "bench" and not Path(name).is_absolute():
        path = scenario_file.parent / name
    parameters = load_hydraulic_parameters(path)
    if values["supply_pressure"] is not None:  # the pre-charge and the reliefs follow it
        parameters = parameters.with_supply_pressure(values["supply_pressure"])
    fluid, valve, loop = parameters.fluid, parameters.valve, parameters.inner_loop
    if values["bulk_modulus"] is not None:
        fluid = replace(fluid, bulk_modulus=values["bulk_modulus"])
    if values["valve_frequency"] is not None:
        valve = replace(valve, natural_frequency=values["valve_frequency"])
    if values["force_bandwidth"] is not None:
        loop = replace(loop, force_bandwidth=values["force_bandwidth"])
    if values["inner_loop"] is not None:
        loop = replace(loop, mode=values["inner_loop"])
    substeps = None if overridden(values) else parameters.substeps
    if values["substeps"] is not None:
        substeps = values["substeps"]
    return replace(parameters, fluid=fluid, valve=valve, inner_loop=loop, substeps=substeps)
