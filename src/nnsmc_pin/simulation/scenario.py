"""Scenarios as data: TOML files that describe a closed-loop experiment.

A scenario gives a robot, a reference, a payload, friction, actuator limits, the controller's
model error and the controllers' gains.

The bundled scenarios live in ``nnsmc_pin/scenarios``; :func:`load_scenario` takes their name or the
path of a file of your own. Every key is checked when the file loads, against :data:`SCENARIO_SCHEMA`
(the README's "Scenario format" is generated from it): an unknown key or table is an error that names
its line and the closest valid name, and the controllers' gain tables are built once to check them.
Angles are in degrees in the files (keys ending in ``_deg``) and in radians everywhere after loading.
"""

from __future__ import annotations

import inspect
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.controllers.adaptation import WeightBox
from nnsmc_pin.controllers.registry import CONTROLLERS, controller_parameters, make_controller
from nnsmc_pin.exceptions import ConfigurationError, NnsmcError, SchemaError
from nnsmc_pin.model.nominal import NominalModel
from nnsmc_pin.model.robot import RobotModel, load_robot
from nnsmc_pin.resources import scenario_dir
from nnsmc_pin.schema import (
    REQUIRED,
    Invalid,
    Key,
    Kind,
    OpenTable,
    Source,
    Table,
    Variant,
    array,
    check_value,
    choice,
    integer,
    number,
    text,
    validate,
)
from nnsmc_pin.simulation.hydraulics.parameters import (
    SCENARIO_HYDRAULICS_SCHEMA,
    HydraulicParameters,
    scenario_parameters,
)
from nnsmc_pin.simulation.integrators import INTEGRATOR_SCHEMA, integrator_from_table
from nnsmc_pin.simulation.measurement import MEASUREMENT_SCHEMA
from nnsmc_pin.simulation.plant import INTERPOLATIONS, PayloadSchedule
from nnsmc_pin.trajectory import SinusoidalReference, SplineReference, load_reference_table

SIMULATION_MODES = ("sampled", "continuous")
"""How the controller meets the integrator, see :func:`nnsmc_pin.simulation.simulator.simulate`."""

Reference = SinusoidalReference | SplineReference

_PER_JOINT = "number or list of one number per joint"


def _per_joint(minimum: float | None = None, positive: bool = False, finite: bool = True) -> Kind:
    return array(1, minimum, positive, scalar=True, finite=finite, describe=_PER_JOINT)


def _window(value: Any) -> tuple[float, float]:
    window = array(1, minimum=0.0, finite=False).convert(value)
    if window.shape != (2,) or not window[0] < window[1] or not np.isfinite(window[0]):
        raise Invalid(f"must be [start, stop] with 0 <= start < stop (stop may be inf), got {value!r}")
    return float(window[0]), float(window[1])


def _gain_value(flags: bool) -> Kind:
    """A gain as its constructor takes it: numbers, lists of numbers, strings, tables.

    Booleans only for a flag (``flags``), never in place of a number.
    """

    def convert(value: Any) -> Any:
        if not flags and _has_bool(value):
            raise Invalid(f"must be a number or numbers, not a boolean; got {value!r}")
        return value

    return Kind("as the constructor takes it", convert)


def _has_bool(value: Any) -> bool:
    if isinstance(value, bool):
        return True
    if isinstance(value, list):
        return any(_has_bool(item) for item in value)
    return False


def _gain_table(name: str) -> Table:
    """The keys a ``[controllers.NAME]`` table may have: the gains of its configuration's builder.

    Their values are checked by building the controller once the robot is known.
    """
    keys = []
    annotations = inspect.signature(CONTROLLERS[name]).parameters
    for parameter in controller_parameters(name):
        if parameter == "box":
            kind: Kind | Table = WEIGHT_BOX_SCHEMA
        else:
            kind = _gain_value("bool" in str(annotations[parameter].annotation))
        keys.append(Key(parameter, kind, None))
    return Table(tuple(keys), f"Gains of {name}: {CONTROLLERS[name].summary}.")


WEIGHT_BOX_SCHEMA = Table(
    (
        Key(
            "lower",
            array(2),
            REQUIRED,
            doc="5 rows (lambda1, lambda2, k1, k2, k3) of per-joint lower bounds",
        ),
        Key("upper", array(2), REQUIRED, doc="5 rows of per-joint upper bounds"),
    ),
    "The NNSMC's weight box (:class:`~nnsmc_pin.controllers.adaptation.WeightBox`).",
)

_SINUSOID = Table(
    (
        Key("kind", choice("sinusoid", "waypoints", "table"), "sinusoid", doc="the reference's kind"),
        Key("offset_deg", _per_joint(), REQUIRED, "deg", "offset of each joint, eq. (44)-(45)"),
        Key("amplitude_deg", _per_joint(), REQUIRED, "deg", "amplitude of each joint"),
        Key("period", _per_joint(positive=True), REQUIRED, "s", "period of each joint"),
        Key("phase_deg", _per_joint(), 0.0, "deg", "phase of each joint"),
    ),
    "`q_d = offset + amplitude sin(2 pi t / period + phase)` per joint.",
)
_WAYPOINTS = Table(
    (
        Key("kind", choice("sinusoid", "waypoints", "table"), "waypoints", doc="the reference's kind"),
        Key("times", array(1, minimum=0.0), REQUIRED, "s", "increasing times, the first 0"),
        Key("positions_deg", array(2), REQUIRED, "deg", "one row of joint positions per time"),
    ),
    "A clamped cubic spline through the waypoints: C2, zero velocity at both ends.",
)
_TABLE = Table(
    (
        Key("kind", choice("sinusoid", "waypoints", "table"), "table", doc="the reference's kind"),
        Key(
            "file",
            text(),
            REQUIRED,
            doc="CSV or npz of `t, q_d` [s, rad] (optional `v_d, a_d`), relative to the scenario file",
        ),
    ),
    "A recorded trajectory (:func:`~nnsmc_pin.trajectory.load_reference_table`): a quintic "
    "through `q_d, v_d, a_d` (C2), a cubic Hermite through `q_d, v_d` (C1: the acceleration "
    "jumps at the samples) or a not-a-knot cubic through `q_d` (C2).",
)

SCENARIO_SCHEMA = Table(
    (
        Key("name", text(), None, doc="scenario name", default_doc="the file's stem"),
        Key("description", text(), "", doc="one line of text"),
        Key(
            "robot",
            text(),
            "manipulator_3dof",
            doc="bundled robot name, or a path ending in `.urdf` (relative to the scenario file)",
        ),
        Key("duration", number(positive=True), REQUIRED, "s", "simulated time"),
        Key(
            "dt",
            number(positive=True),
            REQUIRED,
            "s",
            "control period: the controller's sampling and adaptation period",
        ),
        Key(
            "mode",
            choice(*SIMULATION_MODES),
            "sampled",
            doc="`sampled`: control law at dt with zero-order hold; `continuous`: control law at "
            "every integrator stage",
        ),
        Key(
            "substeps",
            integer(1, 100_000),
            1,
            doc="RK4 steps per control period, sampled mode with torque sources only",
        ),
        Key(
            "log_period",
            number(positive=True),
            None,
            "s",
            "spacing of the logged samples, a multiple of dt",
            "dt",
        ),
        Key(
            "reference",
            Variant(
                "kind",
                {"sinusoid": _SINUSOID, "waypoints": _WAYPOINTS, "table": _TABLE},
                "sinusoid",
                "The joint reference q_d(t).",
            ),
            REQUIRED,
            doc="the joint reference",
        ),
        Key(
            "payload",
            Table(
                (
                    Key(
                        "times",
                        array(1, minimum=0.0),
                        [0.0],
                        "s",
                        "sample times of the mass profile, increasing, the first 0",
                    ),
                    Key("masses", array(1, minimum=0.0), [0.0], "kg", "payload mass at each time"),
                    Key(
                        "interpolation",
                        choice(*INTERPOLATIONS),
                        "previous",
                        doc="`previous`: steps (each mass holds until the next time); `linear`: ramps",
                    ),
                    Key(
                        "offset",
                        array(1),
                        [0.0, 0.0, 0.0],
                        "m",
                        "the payload's centre of mass in `frame`",
                    ),
                    Key(
                        "frame",
                        text(),
                        None,
                        doc="frame carrying the payload",
                        default_doc="the end effector",
                    ),
                    Key(
                        "inertia",
                        array(2),
                        None,
                        "kg m^2",
                        "rotational inertia about the centre of mass, in `frame` axes, at the "
                        "largest mass (scaled with the mass)",
                        "a point mass",
                    ),
                ),
                "The true payload, unknown to the controller. Masses change at control instants.",
            ),
            {},
        ),
        Key(
            "friction",
            Table(
                (
                    Key(
                        "viscous",
                        _per_joint(minimum=0.0),
                        0.0,
                        "N m s/rad",
                        "f1 of `tau_f = f1 qdot + f2 sign(qdot)`",
                    ),
                    Key("coulomb", _per_joint(minimum=0.0), 0.0, "N m", "f2"),
                ),
                "Joint friction of the plant, unknown to the controller.",
            ),
            {},
        ),
        Key(
            "nominal",
            Table(
                (
                    Key(
                        "mass_scale",
                        _per_joint(positive=True),
                        1.0,
                        doc="controller's model masses / true masses",
                    ),
                    Key(
                        "length_scale",
                        _per_joint(positive=True),
                        1.0,
                        doc="controller's model link lengths / true lengths",
                    ),
                    Key(
                        "payload",
                        number(minimum=0.0),
                        0.0,
                        "kg",
                        "payload mass the controller's model carries, placed as the true payload",
                    ),
                ),
                "The controller's model error relative to the plant (eq. 2).",
            ),
            {},
        ),
        Key(
            "actuators",
            Table(
                (
                    Key(
                        "torque_limit",
                        _per_joint(positive=True, finite=False),
                        None,
                        "N m",
                        "largest deliverable torque (`inf`: none)",
                        "the URDF's effort limits",
                    ),
                    Key(
                        "rate_limit",
                        _per_joint(positive=True, finite=False),
                        None,
                        "N m/s",
                        "largest torque rate, sampled mode only",
                        "none",
                    ),
                ),
                "The plant applies `clip(tau_cmd)`; the logs keep `tau_cmd` and `tau`.",
            ),
            {},
        ),
        Key(
            "metrics",
            Table(
                (
                    Key(
                        "windows",
                        OpenTable(
                            Kind("[start, stop]", _window),
                            describe="window",
                            doc="Named windows `name = [start, stop]` [s]; `stop` may be `inf`.",
                        ),
                        None,
                        "s",
                        "metric windows by name",
                        "whole run, before the first payload change, after the last",
                    ),
                ),
                "Windows of the tracking metrics.",
            ),
            {},
        ),
        Key(
            "measurement",
            MEASUREMENT_SCHEMA,
            None,
            doc="encoder model",
            default_doc="none: the controller reads the true state",
        ),
        Key(
            "integrator",
            INTEGRATOR_SCHEMA,
            None,
            doc="continuous-mode integrator",
            default_doc='`method = "dp45"`',
        ),
        Key(
            "hydraulics",
            SCENARIO_HYDRAULICS_SCHEMA,
            None,
            doc="the hydraulic plant (sampled mode)",
            default_doc="none: ideal torque sources",
        ),
        Key(
            "controllers",
            OpenTable(
                _gain_table,
                tuple(CONTROLLERS),
                "controller",
                "Gain overrides of a controller over its Table 2 defaults: its constructor's "
                "keyword arguments.",
            ),
            {},
            doc="gains by controller name",
        ),
    ),
    "A closed-loop experiment.",
)
"""The scenario format: every key, its kind, unit and default."""


@dataclass(frozen=True)
class Scenario:
    """A closed-loop experiment, validated.

    Attributes:
        name: Scenario name.
        description: One line of text.
        robot: Robot name or URDF path, as :func:`nnsmc_pin.load_robot` takes it.
        duration: Simulated time [s].
        dt: Control period [s]: the controller's sampling and adaptation period in both modes.
        reference: Joint reference.
        payload: End-effector payload over time.
        viscous_friction: f1 [N m s/rad]. Shape (n,).
        coulomb_friction: f2 [N m]. Shape (n,).
        controllers: Per-controller gain overrides (``[controllers.NAME]``), checked; see
            :func:`constructor_options`.
        source: File the scenario was read from.
        mode: ``"sampled"`` or ``"continuous"``.
        substeps: RK4 steps per control period in sampled mode, >= 1.
        log_period: Spacing of the recorded samples [s], a multiple of ``dt``; ``dt`` when None.
        measurement: Encoder model options (``[measurement]``); None: the true state is read.
        integrator: Continuous-mode integrator options (``[integrator]``); None: DP45 defaults.
        nominal: The controller's model error (``[nominal]``).
        torque_limit: Actuator torque limits [N m], shape (n,); None: the URDF's effort limits.
        rate_limit: Actuator torque-rate limits [N m/s], shape (n,); None: no limit.
        windows: Metric windows ``name -> (start, stop)`` [s]; None: the default windows.
        hydraulics: The hydraulic bench's parameters (``[hydraulics]``); None: torque sources.
    """

    name: str
    description: str
    robot: str
    duration: float
    dt: float
    reference: Reference
    payload: PayloadSchedule
    viscous_friction: NDArray[np.float64]
    coulomb_friction: NDArray[np.float64]
    controllers: dict[str, dict[str, Any]]
    source: Path
    mode: str = "sampled"
    substeps: int = 1
    log_period: float | None = None
    measurement: dict[str, Any] | None = None
    integrator: dict[str, Any] | None = None
    nominal: NominalModel = field(default_factory=NominalModel)
    torque_limit: NDArray[np.float64] | None = None
    rate_limit: NDArray[np.float64] | None = None
    windows: dict[str, tuple[float, float]] | None = None
    hydraulics: HydraulicParameters | None = None

    def nominal_robot(self, robot: RobotModel | None = None) -> RobotModel:
        """The controller's model: ``robot`` (the scenario's by default) with ``[nominal]``'s error."""
        return _nominal_robot(self.nominal, self.payload, robot or load_robot(self.robot))


def _nominal_robot(nominal: NominalModel, payload: PayloadSchedule, robot: RobotModel) -> RobotModel:
    return nominal.of(robot, payload.offset, payload.frame, payload.inertia_per_kg)


def bundled_scenarios() -> list[str]:
    """Names of the scenarios that ship with the package."""
    return sorted(path.stem for path in scenario_dir().glob("*.toml") if "sweep" not in path.stem)


def scenario_path(name_or_path: str | os.PathLike[str]) -> Path:
    """The file of a bundled scenario name, or of a path.

    A string ending in ``.toml`` (or a path object) is a file; any other string is a bundled name,
    never a file of that name in the current folder.

    Raises:
        ConfigurationError: Not a bundled name, or not an existing file.
    """
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise ConfigurationError(
            f"A scenario is a bundled name or a TOML path, got {name_or_path!r} "
            f"({type(name_or_path).__name__}); bundled: {bundled_scenarios()}."
        )
    text_ = os.fspath(name_or_path)
    if isinstance(name_or_path, str) and not text_.endswith(".toml"):
        bundled = scenario_dir() / f"{text_}.toml"  # a name is a name, whatever is on disk
        if "/" not in text_ and bundled.is_file():
            return bundled
        raise ConfigurationError(
            f"No bundled scenario {text_!r} (bundled: {bundled_scenarios()}); a scenario file "
            "is a path ending in .toml."
        )
    path = Path(name_or_path)
    if not path.is_file():
        raise ConfigurationError(f"No scenario file {str(path)!r}: it does not exist.")
    return path


def read_toml(path: Path) -> tuple[dict[str, Any], Source]:
    """Parse a TOML file; its tables and the :class:`Source` that locates errors in it.

    Raises:
        ConfigurationError: Unreadable or invalid TOML.
    """
    try:
        text_ = path.read_text(encoding="utf-8")
        return tomllib.loads(text_), Source(path, text_)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError) as e:
        raise ConfigurationError(f"{path}: not a readable TOML file: {e}.") from e


def load_scenario(name_or_path: str | os.PathLike[str], robot: str | None = None) -> Scenario:
    """Load a bundled scenario by name (e.g. ``"paper-sim"``) or a scenario TOML file.

    ``robot`` replaces the file's ``robot`` (a bundled name, or a path ending in ``.urdf``),
    and everything per joint is checked against it.

    Raises:
        SchemaError: An unknown, missing or invalid entry, with its file and line.
        ConfigurationError: Unknown name, unreadable file, or a reference, payload or gain that is
            inconsistent with the robot.
    """
    path = scenario_path(name_or_path)
    data, source = read_toml(path)
    if "grid" in data and "reference" not in data:
        raise ConfigurationError(
            f"{str(path)!r} is a sweep spec, not a scenario: run it with `nnsmc-pin sweep {path}`."
        )
    if robot is not None:
        data["robot"] = str(Path(robot).resolve()) if robot.lower().endswith(".urdf") else robot
    return parse_scenario(data, source)


def parse_scenario(data: dict[str, Any], source: Source) -> Scenario:
    """A :class:`Scenario` from parsed TOML, validated against :data:`SCENARIO_SCHEMA`.

    Raises:
        SchemaError: As :func:`load_scenario`.
    """
    values = validate(data, SCENARIO_SCHEMA, source)
    path = source.path or Path("<scenario>")
    robot_name = values["robot"]
    if robot_name.lower().endswith(".urdf") and not Path(robot_name).is_absolute():
        robot_name = str(path.parent / robot_name)
    try:
        robot = load_robot(robot_name)
    except NnsmcError as e:
        raise source.error((), "robot", str(e)) from e
    n = robot.nv

    def joints(table: str, key: str, value: Any) -> NDArray[np.float64]:
        value = np.asarray(value, dtype=float)
        if value.ndim == 0:
            return np.full(n, float(value))
        if value.shape != (n,):
            raise source.error(
                (table,) if table else (),
                key,
                f"needs one entry per joint of {robot.name!r} ({n}), got {value.tolist()}.",
            )
        return value

    duration, dt = values["duration"], values["dt"]
    if dt > duration:
        raise source.error((), "dt", f"dt = {dt} s is longer than duration = {duration} s.")
    reference = _reference(values["reference"], n, path, source, joints)
    if isinstance(reference, SplineReference) and reference.end < duration - 1e-9 * reference.end:
        end = reference.end
        raise source.error(
            ("reference",),
            None,
            f"ends at t = {end} s, before the end of the run ({duration} s); extend it or "
            "shorten `duration`.",
        )
    payload_values = values["payload"]
    try:
        payload = PayloadSchedule(
            payload_values["times"],
            payload_values["masses"],
            payload_values["interpolation"],
            payload_values["offset"],
            payload_values["frame"],
            payload_values["inertia"],
        )
        payload.attachment(robot)
    except NnsmcError as e:
        raise source.error(("payload",), None, str(e)) from e
    nominal_values = values["nominal"]
    nominal = NominalModel(
        joints("nominal", "mass_scale", nominal_values["mass_scale"]),
        joints("nominal", "length_scale", nominal_values["length_scale"]),
        nominal_values["payload"],
    )
    actuators = values["actuators"]
    torque_limit, rate_limit = actuators["torque_limit"], actuators["rate_limit"]
    if rate_limit is not None and values["mode"] == "continuous":
        raise source.error(
            ("actuators",),
            "rate_limit",
            "applies per control period, in mode = 'sampled' only; remove it or use the sampled mode.",
        )
    for key, mode in (("integrator", "continuous"), ("substeps", "sampled")):
        if key in data and values["mode"] != mode:
            raise source.error(
                (), key, f"applies to mode = {mode!r} only; remove it or set mode = {mode!r}."
            )
    windows = values["metrics"]["windows"]
    if windows and "whole" in windows:
        raise source.error(
            ("metrics", "windows"),
            "whole",
            "is the built-in window of the whole run; name yours otherwise.",
        )
    late = late_window(windows, duration)
    if late is not None:
        raise source.error(("metrics", "windows"), *late)
    if values["integrator"] is not None:
        try:
            integrator_from_table(data["integrator"], source).check_period(dt)
        except SchemaError:
            raise
        except NnsmcError as e:
            raise source.error(("integrator",), None, str(e)) from e
    hydraulics = None
    if values["hydraulics"] is not None:
        if values["mode"] != "sampled":
            raise source.error(
                ("hydraulics",), None, "the hydraulic plant runs in mode = 'sampled' only."
            )
        if "substeps" in data:
            raise source.error(
                (),
                "substeps",
                "sets the torque sources' RK4 steps; the hydraulic bench sets its own "
                "(use substeps in [hydraulics]).",
            )
        try:
            hydraulics = scenario_parameters(values["hydraulics"], path)
        except SchemaError:
            raise
        except NnsmcError as e:
            raise source.error(("hydraulics",), "parameters", str(e)) from e
        if len(hydraulics.actuators) != n:
            raise source.error(
                ("hydraulics",),
                "parameters",
                f"gives {len(hydraulics.actuators)} actuators for the {n} joints of {robot.name!r}.",
            )
    controllers = {}
    nominal_robot = _nominal_robot(nominal, payload, robot)
    for name, gains in values["controllers"].items():
        options = _gain_options(gains)
        try:
            make_controller(name, nominal_robot, dt, **constructor_options(options))
        except NnsmcError as e:
            raise source.error(("controllers",), name, str(e)) from e
        controllers[name] = options
    return Scenario(
        name=values["name"] or path.stem,
        description=values["description"],
        robot=robot_name,
        duration=duration,
        dt=dt,
        reference=reference,
        payload=payload,
        viscous_friction=joints("friction", "viscous", values["friction"]["viscous"]),
        coulomb_friction=joints("friction", "coulomb", values["friction"]["coulomb"]),
        controllers=controllers,
        source=path,
        mode=values["mode"],
        substeps=values["substeps"],
        log_period=values["log_period"],
        measurement=data.get("measurement"),
        integrator=data.get("integrator"),
        nominal=nominal,
        torque_limit=None if torque_limit is None else joints("actuators", "torque_limit", torque_limit),
        rate_limit=None if rate_limit is None else joints("actuators", "rate_limit", rate_limit),
        windows=windows,
        hydraulics=hydraulics,
    )


def late_window(
    windows: dict[str, tuple[float, float]] | None, duration: float
) -> tuple[str, str] | None:
    """The first metric window that starts at or after the end of a ``duration`` [s] run.

    Returns ``(name, reason)``, or None when every window starts inside the run.
    """
    for name, (start, _) in (windows or {}).items():
        if start >= duration:
            return name, f"starts at {start} s, at or after the end of the run ({duration} s)."
    return None


def _gain_options(gains: dict[str, Any]) -> dict[str, Any]:
    return {key: value for key, value in gains.items() if value is not None}


def constructor_options(gains: dict[str, Any]) -> dict[str, Any]:
    """A checked gain table as constructor keywords: a ``box`` table becomes a :class:`WeightBox`."""
    options = dict(gains)
    if isinstance(options.get("box"), dict):
        options["box"] = WeightBox(options["box"]["lower"], options["box"]["upper"])
    return options


def _reference(values: dict[str, Any], n: int, path: Path, source: Source, joints: Any) -> Reference:
    kind = values["kind"]
    try:
        if kind == "sinusoid":
            return SinusoidalReference.from_degrees(
                *(
                    joints("reference", key, values[key])
                    for key in ("offset_deg", "amplitude_deg", "period", "phase_deg")
                )
            )
        if kind == "waypoints":
            positions = values["positions_deg"]
            if positions.shape[1:] != (n,):
                raise source.error(
                    ("reference",),
                    "positions_deg",
                    f"needs rows of {n} joint positions, got shape {positions.shape}.",
                )
            return SplineReference.from_waypoints(values["times"], np.deg2rad(positions))
        file = Path(values["file"])
        return load_reference_table(file if file.is_absolute() else path.parent / file, n)
    except NnsmcError as e:
        if getattr(e, "key", None):
            raise
        raise source.error(("reference",), None, str(e)) from e


GAINS_SCHEMA = OpenTable(_gain_table, tuple(CONTROLLERS), "controller")
"""Gain tables by controller name, as ``[controllers]`` of a scenario or ``[gains]`` of a sweep."""


def check_gains(
    name: str, gains: dict[str, Any], source: Source, table: tuple[str, ...]
) -> dict[str, Any]:
    """Check the gain table of controller ``name`` at ``[table.name]`` against its constructor.

    Returns the entries given (a ``box`` stays a table, see :func:`constructor_options`).

    Raises:
        SchemaError: Unknown controller or key, with the closest valid name.
    """
    checked = check_value({name: gains}, GAINS_SCHEMA, source, table[:-1], table[-1])
    return _gain_options(checked[name])
