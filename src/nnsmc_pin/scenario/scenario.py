"""Scenarios as data: TOML files that describe a closed-loop experiment.

A scenario gives a robot, a reference, a payload, friction, actuator limits, the controller's
model error and the controllers' gains.

The bundled scenarios live in ``nnsmc_pin/scenarios``; :func:`load_scenario` takes their name or the
path of a file of your own (:mod:`.files`). Every key is checked when the file loads,
against :data:`~nnsmc_pin.scenario.file_format.SCENARIO_SCHEMA`: an unknown key or table is an
error that names its line and the closest valid name, and the controllers' gain tables
(:mod:`.gain_tables`) are built once to check them. Angles are in degrees in the files (keys ending
in ``_deg``) and in radians everywhere after loading. The ``[reference]`` table is read by
:mod:`.reference`, the ``[hydraulics]`` table by :mod:`.bench_table`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import ConfigurationError, NnsmcError, SchemaError
from nnsmc_pin.model.nominal import NominalModel
from nnsmc_pin.model.nominal_file import NominalFile, read_nominal_file
from nnsmc_pin.model.robot import RobotModel, load_robot
from nnsmc_pin.plant.hydraulics.parameters import HydraulicParameters
from nnsmc_pin.plant.integrator_table import integrator_from_table
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.scenario.bench_table import bench_parameters
from nnsmc_pin.scenario.file_format import SCENARIO_SCHEMA, SIMULATION_MODES
from nnsmc_pin.scenario.files import bundled_scenarios, read_toml, scenario_path
from nnsmc_pin.scenario.gain_tables import constructor_options, gain_options
from nnsmc_pin.scenario.reference import Reference, parse_reference
from nnsmc_pin.schema import Source, validate
from nnsmc_pin.trajectory import SplineReference
from nnsmc_pin.windows import short_window

__all__ = [
    "SCENARIO_SCHEMA",
    "SIMULATION_MODES",
    "Reference",
    "Scenario",
    "bundled_scenarios",
    "load_scenario",
    "parse_scenario",
    "read_toml",
    "scenario_path",
    "short_metric_window",
]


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
        dynamics: The native engine's rigid-body terms, ``"generated"`` or ``"pinocchio"``; None:
            generated where it builds (:mod:`nnsmc_pin.simulation.generated_dynamics`).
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
    dynamics: str | None = None

    def nominal_robot(self, robot: RobotModel | None = None) -> RobotModel:
        """The controller's model: ``robot`` (the scenario's by default) with ``[nominal]``'s error."""
        return _nominal_robot(self.nominal, self.payload, robot or load_robot(self.robot))


def _nominal_robot(nominal: NominalModel, payload: PayloadSchedule, robot: RobotModel) -> RobotModel:
    return nominal.of(robot, payload.offset, payload.frame, payload.inertia_per_kg)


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
    reference = parse_reference(values["reference"], n, path, source, joints)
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
        _nominal_file(nominal_values["model"], path, source, robot),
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
    short = short_metric_window(windows, duration, values["log_period"] or dt)
    if short is not None:
        raise source.error(("metrics", "windows"), short[0], f"{short[1]}; widen it.")
    if values["integrator"] is not None:
        try:
            integrator_from_table(data["integrator"], source).check_period(dt)
        except SchemaError:
            raise
        except NnsmcError as e:
            raise source.error(("integrator",), None, str(e)) from e
    hydraulics = bench_parameters(values, data, robot, reference, dt, path, source)
    controllers = {}
    nominal_robot = _nominal_robot(nominal, payload, robot)
    for name, gains in values["controllers"].items():
        options = gain_options(gains)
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
        dynamics=values["dynamics"],
    )


def _nominal_file(
    value: str | None, path: Path, source: Source, robot: RobotModel
) -> NominalFile | None:
    """The ``[nominal] model`` file, relative to the scenario's folder, checked against ``robot``."""
    if value is None:
        return None
    file = Path(value)
    resolved = file if file.is_absolute() else path.parent / file
    try:
        nominal = read_nominal_file(resolved)
        nominal.parameters.apply(robot)
    except NnsmcError as e:
        raise source.error(("nominal",), "model", str(e)) from e
    return nominal


def short_metric_window(
    windows: dict[str, tuple[float, float]] | None, duration: float, period: float
) -> tuple[str, str] | None:
    """The first metric window too short for metrics in a ``duration`` [s] run logged every ``period``.

    A window that starts at or after the end of the run, or holds fewer samples than
    :func:`nnsmc_pin.windows.minimum_window_samples` (100 at the paper's 1 ms), is too short.

    Returns:
        ``(name, reason)``, the reason a sentence without its final period; None when every window
        holds enough samples.
    """
    for name, (start, stop) in (windows or {}).items():
        reason = short_window(start, stop, duration, period)
        if reason is not None:
            return name, reason
    return None
