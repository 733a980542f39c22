"""Sweep specifications: a base scenario, the controllers, and the grid of perturbations.

A sweep is the Cartesian product of its axes, one run per point (:class:`RunSpec`)::

    controllers x payload_mass x payload_step_time x mass_scale x length_scale
                x friction_scale x position_noise x supply_pressure_scale
                x bulk_modulus_scale x valve_bandwidth_scale x replicate

* ``payload_mass`` [kg] *scales* the scenario's payload profile so that its largest mass becomes
  ``payload_mass`` (every mass times ``payload_mass / max(masses)``); ``payload_step_time`` [s]
  *shifts* the whole profile in time so that its first change happens then. A sweep never
  replaces the profile: a ramp stays a ramp, a staircase a staircase.
* ``mass_scale`` and ``length_scale`` are errors of the *nominal* model (eq. 2), multiplying the
  scenario's ``[nominal]`` factors: the controller is built on the scaled model while the plant
  stays the true robot.
* ``friction_scale`` multiplies the plant's viscous and Coulomb coefficients.
* ``position_noise`` [rad] is the standard deviation of the encoder noise of
  :class:`~nnsmc_pin.simulation.measurement.MeasurementModel`; the velocity the controller sees is
  its backward difference. ``replicate`` counts ``repeats`` noise realizations per point.
* ``supply_pressure_scale``, ``bulk_modulus_scale`` and ``valve_bandwidth_scale`` multiply the
  supply pressure ``p_s``, the bulk modulus ``beta`` and the servo valves' natural frequency of the
  scenario's ``[hydraulics]`` bench (issue 10). A scenario without one takes only 1. A run with a
  factor other than 1 chooses its RK4 substeps from its own fastest eigenvalue.

Every run gets a stable id: a hash of its parameters and of the sweep's context (scenario, duration,
controller gains, measurement options), so a changed spec never reuses a stale result. The noise
seed of a run is derived from the spec's ``seed`` and the run's parameters *except the controller*:
all controllers at one grid point see the same noise realization (common random numbers), which
makes the per-point comparison of controllers fairer. The hydraulic factors enter the id and the
seed only when they differ from 1, so the runs of a torque-source sweep keep the ids (and the saved
results) they had before those axes existed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nnsmc_pin.controllers.adaptation import default_learning_rates
from nnsmc_pin.controllers.registry import CONTROLLERS, make_controller
from nnsmc_pin.exceptions import ConfigurationError, NnsmcError, SchemaError
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.resources import scenario_dir
from nnsmc_pin.schema import (
    REQUIRED,
    Invalid,
    Key,
    Kind,
    OpenTable,
    Source,
    Table,
    array,
    check_value,
    closest,
    integer,
    markdown,
    number,
    text,
    validate,
)
from nnsmc_pin.simulation.measurement import MEASUREMENT_SCHEMA, MeasurementModel
from nnsmc_pin.simulation.plant import PayloadSchedule
from nnsmc_pin.simulation.scenario import (
    SCENARIO_SCHEMA,
    Scenario,
    check_gains,
    constructor_options,
    load_scenario,
    read_toml,
)
from nnsmc_pin.trajectory import SplineReference

AXES: tuple[str, ...] = (
    "payload_mass",
    "payload_step_time",
    "mass_scale",
    "length_scale",
    "friction_scale",
    "position_noise",
    "supply_pressure_scale",
    "bulk_modulus_scale",
    "valve_bandwidth_scale",
)
"""Keys of the ``[grid]`` table, in the order of the product (after the controllers)."""

HYDRAULIC_AXES: tuple[str, ...] = (
    "supply_pressure_scale",
    "bulk_modulus_scale",
    "valve_bandwidth_scale",
)
"""The axes that scale the scenario's ``[hydraulics]`` bench; only 1 without one."""

RATE_SCALES = ("learning_rate_scale", "slope_rate_scale", "gain_rate_scale")
"""NNSMC pseudo-gains: factors on :func:`default_learning_rates` (all rows, the two slope rows
``lambda1, lambda2``, or the three gain rows ``k1, k2, k3``)."""

AXIS_UNITS = {"payload_mass": "kg", "payload_step_time": "s", "position_noise": "rad"}

AXIS_DOCS = {
    "payload_mass": "largest mass of the scenario's payload profile, which is scaled to it",
    "payload_step_time": "time of the profile's first change, which is shifted to it",
    "mass_scale": "nominal model masses / true masses, times the scenario's [nominal]",
    "length_scale": "nominal model link lengths / true lengths, times the scenario's [nominal]",
    "friction_scale": "factor on the plant's friction coefficients",
    "position_noise": "encoder noise std (> 0 switches on the encoder model)",
    "supply_pressure_scale": "factor on the [hydraulics] supply pressure p_s (hydraulic scenarios only)",
    "bulk_modulus_scale": "factor on the [hydraulics] bulk modulus beta (hydraulic scenarios only)",
    "valve_bandwidth_scale": "factor on the servo valves' natural frequency (hydraulic scenarios only)",
}


def _identity(fields: dict[str, Any]) -> dict[str, Any]:
    """``fields`` without the hydraulic factors at 1: what ids and seeds hash.

    Torque-source runs thereby keep the ids and noise seeds they had before the hydraulic axes.
    """
    return {k: v for k, v in fields.items() if not (k in HYDRAULIC_AXES and v == 1.0)}


def _digest(payload: object, length: int = 16) -> str:
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=_jsonable)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:length]


def _reference_fields(reference: object) -> dict[str, object]:
    """What defines a reference, for the digest: a sinusoid's constants, a spline's arrays' hash."""
    if isinstance(reference, SplineReference):
        arrays = reference.breaks.tobytes() + reference.coefficients.tobytes()
        return {"spline": hashlib.sha256(arrays).hexdigest(), "shape": reference.coefficients.shape}
    return {key: getattr(reference, key) for key in ("offset", "amplitude", "period", "phase")}


def _payload_fields(payload: PayloadSchedule) -> dict[str, object]:
    """What defines a payload profile, for the digest."""
    return {
        "times": payload.times,
        "masses": payload.masses,
        "interpolation": payload.interpolation,
        "offset": payload.offset,
        "frame": payload.frame,
        "inertia": payload.inertia,
    }


def _jsonable(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serializable: {value!r}")


@dataclass(frozen=True)
class ControllerEntry:
    """One controller of a sweep: a registry controller with its gain overrides.

    Attributes:
        label: Name in the results, e.g. ``"nnsmc"`` or a variant such as ``"nnsmc-fast"``.
        controller: Registry name (:data:`~nnsmc_pin.controllers.registry.CONTROLLERS`).
        gains: Constructor keyword arguments as canonical JSON (hashable); NNSMC also takes the
            :data:`RATE_SCALES` factors.
    """

    label: str
    controller: str
    gains: str = "{}"

    @classmethod
    def make(cls, label: str, controller: str, gains: dict[str, Any] | None = None) -> ControllerEntry:
        """Build an entry from a gain dictionary (numbers, lists or arrays)."""
        return cls(label, controller, json.dumps(gains or {}, sort_keys=True, default=_jsonable))

    @property
    def gain_table(self) -> dict[str, Any]:
        """The gain overrides as a dictionary."""
        return json.loads(self.gains)

    def constructor_gains(self, dt: float, nv: int) -> dict[str, Any]:
        """Keyword arguments for :func:`make_controller`, learning-rate scales resolved.

        Args:
            dt: Control period [s].
            nv: Number of joints.
        """
        gains = constructor_options(self.gain_table)  # a box table becomes a WeightBox
        scales = {key: gains.pop(key) for key in RATE_SCALES if key in gains}
        if scales:
            if self.controller != "nnsmc":
                raise ConfigurationError(
                    f"Controller {self.label!r} ({self.controller}) has {sorted(scales)}, which only "
                    "the nnsmc controller takes."
                )
            rates = np.array(gains.get("learning_rates", default_learning_rates(dt, nv)), dtype=float)
            rates = np.broadcast_to(rates, (5, nv)).copy()
            rates *= scales.get("learning_rate_scale", 1.0)
            rates[:2] *= scales.get("slope_rate_scale", 1.0)
            rates[2:] *= scales.get("gain_rate_scale", 1.0)
            gains["learning_rates"] = rates
        return gains


@dataclass(frozen=True)
class RunSpec:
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
        return _digest(_identity(dataclasses.asdict(self)))

    @property
    def point(self) -> tuple[object, ...]:
        """The grid point without the controller: runs of one point are compared head to head."""
        return tuple(getattr(self, name) for name in AXES) + (self.replicate,)

    def parameters(self) -> dict[str, object]:
        """The swept parameters as a dictionary (the run's columns of the table)."""
        return {name: getattr(self, name) for name in ("controller", *AXES, "replicate", "seed")}


@dataclass(frozen=True)
class SweepSpec:
    """A robustness sweep.

    Attributes:
        name: Sweep name.
        description: One line of text.
        scenario: Base scenario: robot, reference, control period, mode, friction.
        duration: Simulated time of every run [s].
        controllers: Controller entries, in order.
        grid: Values of each axis of :data:`AXES`.
        repeats: Noise realizations per grid point, >= 1.
        seed: Master seed; each run's noise seed is derived from it.
        measurement: Base encoder options (keys of ``MeasurementModel`` except ``position_noise``
            and ``seed``), or None. The measurement model is used when it is given or a run has
            ``position_noise > 0``.
        source: File the spec was read from, if any.
    """

    name: str
    description: str
    scenario: Scenario
    duration: float
    controllers: tuple[ControllerEntry, ...]
    grid: dict[str, tuple[float, ...]]
    repeats: int = 1
    seed: int = 0
    measurement: dict[str, Any] | None = None
    source: Path | None = None

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def context(self) -> str:
        """Digest of everything but the grid that determines a run's result."""
        s = self.scenario
        return _digest(
            {
                "robot": s.robot,
                "dt": s.dt,
                "mode": s.mode,
                "substeps": s.substeps,
                "log_period": s.log_period,
                "integrator": s.integrator,
                "reference": _reference_fields(s.reference),
                "payload": _payload_fields(s.payload),
                "nominal": s.nominal.metadata(),
                "actuators": [s.torque_limit, s.rate_limit],
                "viscous": s.viscous_friction,
                "coulomb": s.coulomb_friction,
                "duration": self.duration,
                "controllers": [dataclasses.astuple(entry) for entry in self.controllers],
                "measurement": self.measurement,
                # Only when present, so that torque-source sweeps keep their context.
                **(
                    {}
                    if s.hydraulics is None
                    else {"hydraulics": dataclasses.asdict(dataclasses.replace(s.hydraulics, source=""))}
                ),
            }
        )

    def entry(self, label: str) -> ControllerEntry:
        """The controller entry called ``label``."""
        for entry in self.controllers:
            if entry.label == label:
                return entry
        raise ConfigurationError(
            f"No controller {label!r} in sweep {self.name!r}; it has {self.labels}."
        )

    @property
    def labels(self) -> list[str]:
        """Controller labels, in order."""
        return [entry.label for entry in self.controllers]

    def uses_measurement(self, position_noise: float) -> bool:
        """Whether a run with this noise level reads its state through the encoder model."""
        return self.measurement is not None or position_noise > 0.0

    def runs(self) -> list[RunSpec]:
        """All runs, controllers outermost, then the axes in :data:`AXES` order, then replicates."""
        context = self.context
        runs = []
        axes = [self.grid[name] for name in AXES]
        for label in self.labels:
            for values in itertools.product(*axes, range(self.repeats)):
                point = dict(zip(AXES, values[:-1]))
                replicate = int(values[-1])
                noisy = point["position_noise"] > 0.0 or (
                    self.measurement is not None and self.measurement.get("velocity_noise", 0.0) > 0.0
                )
                seed = _derive_seed(self.seed, point, replicate, context) if noisy else 0
                runs.append(RunSpec(label, **point, replicate=replicate, seed=seed, context=context))
        return runs

    @property
    def size(self) -> int:
        """Number of runs."""
        return len(self.controllers) * self.repeats * math.prod(len(v) for v in self.grid.values())

    def run_scenario(self, run: RunSpec) -> Scenario:
        """The base scenario with the run's payload, model error, friction, bench and duration.

        The payload profile is scaled and shifted, never replaced; the measurement is the run's.
        The hydraulic bench is scaled only when a factor differs from 1 (it then chooses its own
        substeps).
        """
        base = self.scenario
        payload = base.payload
        top = float(payload.masses.max())
        if run.payload_mass != top:
            payload = payload.scaled(run.payload_mass / top)
        start = base.payload.step_time
        if start is not None and run.payload_step_time != start:
            payload = payload.shifted(run.payload_step_time - start)
        nominal = dataclasses.replace(
            base.nominal,
            mass_scale=base.nominal.mass_scale * run.mass_scale,
            length_scale=base.nominal.length_scale * run.length_scale,
        )
        hydraulics = base.hydraulics
        factors = {axis: getattr(run, axis) for axis in HYDRAULIC_AXES}
        if any(value != 1.0 for value in factors.values()):
            if hydraulics is None:
                raise ConfigurationError(
                    f"{', '.join(f'{k} = {v:g}' for k, v in factors.items())}: scenario "
                    f"{base.name!r} has no [hydraulics] bench to scale; use a hydraulic scenario "
                    "such as paper-bench, or keep these factors at 1."
                )
            hydraulics = hydraulics.scaled(
                supply_pressure=run.supply_pressure_scale,
                bulk_modulus=run.bulk_modulus_scale,
                valve_bandwidth=run.valve_bandwidth_scale,
            )
        return dataclasses.replace(
            base,
            duration=self.duration,
            payload=payload,
            nominal=nominal,
            hydraulics=hydraulics,
            viscous_friction=base.viscous_friction * run.friction_scale,
            coulomb_friction=base.coulomb_friction * run.friction_scale,
            measurement=None,
        )

    def run_windows(self, run: RunSpec) -> dict[str, tuple[float, float]] | None:
        """The metric windows of a run, ``name -> (start, stop)`` [s].

        The scenario's ``[metrics] windows``, or ``before`` the shifted profile's first change and
        ``after`` its last (empty: only the whole run).

        Taken from the profile's times, not from its masses, so that a run scaled to 0 kg has the
        windows of the other runs of its step time.
        """
        if self.scenario.windows is not None:
            return self.scenario.windows
        payload = self.scenario.payload
        first, last = payload.step_time, payload.settle_time
        if first is None or last is None or run.payload_step_time <= 0.0:
            return {}
        shift = run.payload_step_time - first
        windows = {"before": (0.0, first + shift)}
        if last + shift < self.duration:
            windows["after"] = (last + shift, math.inf)
        return windows

    def measurement_model(self, run: RunSpec) -> MeasurementModel | None:
        """The run's encoder model, or None when it reads the true state."""
        if not self.uses_measurement(run.position_noise):
            return None
        table = dict(self.measurement or {"counts_per_rev": None})
        return MeasurementModel(**table, position_noise=run.position_noise, seed=run.seed)


def _derive_seed(master: int, point: dict[str, float], replicate: int, context: str) -> int:
    # SHA-256, not hash(): Python's string hashing is salted per process.
    digest = _digest(
        {"seed": master, "point": _identity(point), "replicate": replicate, "context": context}
    )
    return int(digest[:15], 16)


def _validate(spec: SweepSpec) -> None:
    if not spec.controllers:
        raise ConfigurationError("controllers: a sweep needs at least one controller.")
    labels = spec.labels
    if len(set(labels)) != len(labels):
        raise ConfigurationError(f"controllers: labels must be unique, got {labels}.")
    missing = [axis for axis in AXES if axis not in spec.grid]
    if missing:
        raise ConfigurationError(f"grid: missing axes {missing}.")
    for axis, values in spec.grid.items():
        if axis not in AXES:
            raise ConfigurationError(f"grid.{axis}: unknown axis; the axes are {list(AXES)}.")
        if not values:
            raise ConfigurationError(f"grid.{axis}: needs at least one value.")
        for value in values:
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
            ):
                raise ConfigurationError(f"grid.{axis}: values must be finite numbers, got {value!r}.")
        positive = axis in ("mass_scale", "length_scale", *HYDRAULIC_AXES)
        if any((v <= 0.0) if positive else (v < 0.0) for v in values):
            raise ConfigurationError(
                f"grid.{axis}: values must be {'> 0' if positive else '>= 0'}, got {list(values)}."
            )
        if len(set(values)) != len(values):
            raise ConfigurationError(f"grid.{axis}: values repeat, got {list(values)}.")
    if not (isinstance(spec.duration, (int, float)) and spec.duration > 0.0):
        raise ConfigurationError(f"duration must be > 0 [s], got {spec.duration!r}.")
    late = [t for t in spec.grid["payload_step_time"] if t >= spec.duration]
    if late:
        raise ConfigurationError(
            f"grid.payload_step_time: steps {late} s are not before the end of the run "
            f"(duration = {spec.duration} s)."
        )
    payload = spec.scenario.payload
    if float(payload.masses.max()) == 0.0 and any(m != 0.0 for m in spec.grid["payload_mass"]):
        raise ConfigurationError(
            f"grid.payload_mass scales the scenario's payload profile, but scenario "
            f"{spec.scenario.name!r} carries none; give it a [payload] profile (times, masses)."
        )
    if payload.step_time is None and spec.grid["payload_step_time"] != (0.0,):
        raise ConfigurationError(
            f"grid.payload_step_time shifts the scenario's payload profile, but the payload of "
            f"scenario {spec.scenario.name!r} never changes; give it a [payload] profile that does."
        )
    _validate_hydraulic_axes(spec)
    if isinstance(spec.repeats, bool) or not isinstance(spec.repeats, int) or spec.repeats < 1:
        raise ConfigurationError(f"repeats must be an integer >= 1, got {spec.repeats!r}.")
    if isinstance(spec.seed, bool) or not isinstance(spec.seed, int) or spec.seed < 0:
        raise ConfigurationError(f"seed must be an integer >= 0, got {spec.seed!r}.")
    if spec.measurement is not None:
        options = validate(spec.measurement, SWEEP_MEASUREMENT_SCHEMA, None, ("measurement",))
        MeasurementModel(**options)
    if spec.scenario.mode == "continuous" and (
        spec.measurement is not None or any(v > 0.0 for v in spec.grid["position_noise"])
    ):
        raise ConfigurationError(
            f"measurement / grid.position_noise: scenario {spec.scenario.name!r} runs in continuous "
            "mode, where the encoder model is not available; use a sampled scenario."
        )
    robot = load_robot(spec.scenario.robot)
    for entry in spec.controllers:
        if entry.controller not in CONTROLLERS:
            raise ConfigurationError(
                f"controllers: unknown controller {entry.controller!r} for {entry.label!r}; choose "
                f"one of {list(CONTROLLERS)}."
            )
        try:
            make_controller(
                entry.controller,
                robot,
                spec.scenario.dt,
                **entry.constructor_gains(spec.scenario.dt, robot.nv),
            )
        except NnsmcError as e:
            raise ConfigurationError(f"gains.{entry.label}: {e}") from e


def _validate_hydraulic_axes(spec: SweepSpec) -> None:
    """The hydraulic factors: only 1 without a bench, and a supply that stays above the tank."""
    hydraulics = spec.scenario.hydraulics
    if hydraulics is None:
        scaled = {axis: list(spec.grid[axis]) for axis in HYDRAULIC_AXES if spec.grid[axis] != (1.0,)}
        if scaled:
            raise ConfigurationError(
                f"grid: {', '.join(f'{k} = {v}' for k, v in scaled.items())} scale the scenario's "
                f"[hydraulics] bench, but scenario {spec.scenario.name!r} drives its joints with "
                "ideal torque sources; use a hydraulic scenario such as paper-bench, or remove "
                "these axes (or set them to 1)."
            )
        return
    fluid = hydraulics.fluid
    low = [
        v for v in spec.grid["supply_pressure_scale"] if v * fluid.supply_pressure <= fluid.tank_pressure
    ]
    if low:
        raise ConfigurationError(
            f"grid.supply_pressure_scale: {low} put the supply pressure (p_s = "
            f"{fluid.supply_pressure:g} Pa) at or below the tank pressure ({fluid.tank_pressure:g} Pa); "
            "use larger factors."
        )


def resolve_spec_path(name_or_path: str | os.PathLike[str]) -> Path:
    """A spec file: the path itself, or a bundled spec by name (e.g. ``"sweep-paper"``).

    Raises:
        ConfigurationError: Neither a file nor a bundled spec.
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    bundled = scenario_dir() / f"{name_or_path}.toml"
    if bundled.is_file():
        return bundled
    available = sorted(p.stem for p in scenario_dir().glob("*sweep*.toml"))
    raise ConfigurationError(
        f"No sweep spec {str(name_or_path)!r}: not a file, and not one of the bundled specs {available}."
    )


def load_sweep_spec(name_or_path: str | os.PathLike[str]) -> SweepSpec:
    """Read a sweep spec TOML file, or a bundled one by name.

    Raises:
        ConfigurationError: Unreadable file, unknown key, or an invalid value; the message names
            the offending key.
    """
    path = resolve_spec_path(name_or_path)
    data, source = read_toml(path)
    return parse_sweep_spec(data, path, source)


def _names() -> Kind:
    def convert(value: Any) -> list[str]:
        if not isinstance(value, list) or not value or not all(isinstance(n, str) for n in value):
            raise Invalid(f"must be a non-empty list of controller names or labels, got {value!r}")
        return value

    return Kind("list of strings", convert)


def _axis(value: Any) -> tuple[float, ...]:
    values = array(1, finite=True, scalar=True).convert(value)
    return tuple(float(v) for v in np.atleast_1d(values))


_ANY_TABLE = OpenTable(Kind("value", lambda value: value), describe="key")

SWEEP_MEASUREMENT_SCHEMA = Table(
    tuple(key for key in MEASUREMENT_SCHEMA.keys if key.name not in ("position_noise", "seed")),
    "Base encoder options of every run (position_noise is a grid axis, the seed is derived).",
)

SWEEP_SCHEMA = Table(
    (
        Key("name", text(), None, doc="sweep name", default_doc="the file's stem"),
        Key("description", text(), "", doc="one line of text"),
        Key(
            "scenario",
            text(),
            REQUIRED,
            doc="base scenario: a bundled name or a TOML path (relative to this file)",
        ),
        Key(
            "duration", number(positive=True), None, "s", "simulated time of each run", "the scenario's"
        ),
        Key("seed", integer(0), 0, doc="master seed of the noise"),
        Key("repeats", integer(1), 1, doc="noise realizations per grid point"),
        Key(
            "controllers",
            _names(),
            ["pd", "pdg", "smc", "nnsmc"],
            doc="controller names or variant labels",
        ),
        Key(
            "grid",
            Table(
                tuple(
                    Key(
                        axis,
                        Kind("number or list of numbers", _axis),
                        None,
                        AXIS_UNITS.get(axis, ""),
                        AXIS_DOCS[axis],
                        "the scenario's (1 for the factors, 0 for the noise)",
                    )
                    for axis in AXES
                ),
                "The axes of the product.",
            ),
            {},
        ),
        Key("measurement", SWEEP_MEASUREMENT_SCHEMA, None, doc="base encoder options"),
        Key(
            "gains",
            OpenTable(
                _ANY_TABLE,
                describe="label",
                doc="Gain overrides by controller label, the keys of that controller's "
                "`[controllers.NAME]`; `nnsmc` also takes `learning_rate_scale`, "
                "`slope_rate_scale` and `gain_rate_scale`.",
            ),
            {},
            doc="gain overrides by label",
        ),
        Key(
            "variants",
            OpenTable(
                _ANY_TABLE,
                describe="label",
                doc="New labels: `controller = NAME` (a registry name) and that controller's gains.",
            ),
            {},
            doc="new labels: `controller = NAME` and its gains",
        ),
    ),
    "A robustness sweep.",
)
"""The sweep-spec format."""


def format_reference() -> str:
    """The README's reference of the scenario and sweep formats, Markdown, from the schemas."""
    return (
        "### Scenario keys\n\n"
        + markdown(SCENARIO_SCHEMA).replace("#### Top level", "#### Top level of a scenario")
        + "\n### Sweep-spec keys\n\n"
        + markdown(SWEEP_SCHEMA).replace("#### Top level", "#### Top level of a sweep spec")
    )


def parse_sweep_spec(
    data: dict[str, Any], path: Path | None = None, source: Source | None = None
) -> SweepSpec:
    """Build a :class:`SweepSpec` from the parsed TOML (see :func:`load_sweep_spec`).

    Args:
        data: The TOML document as a dictionary.
        path: The file it came from; a relative ``scenario`` path is resolved against its folder.
        source: Its text, to locate errors by line.
    """
    source = source or Source(path)
    values = validate(data, SWEEP_SCHEMA, source)
    scenario_ref = values["scenario"]
    if path is not None and (path.parent / scenario_ref).is_file():
        scenario_ref = str(path.parent / scenario_ref)
    try:
        scenario = load_scenario(scenario_ref)
    except SchemaError:
        raise
    except NnsmcError as e:
        raise source.error((), "scenario", str(e)) from e
    duration = values["duration"] or scenario.duration

    names = values["controllers"]
    gains, variants = values["gains"], values["variants"]
    entries = []
    for label in names:
        if label in variants:
            variant = dict(variants[label])
            controller = variant.pop("controller", None)
            if not isinstance(controller, str):
                raise source.error(
                    ("variants", label),
                    "controller",
                    f"needs the registry name of the controller, one of {list(CONTROLLERS)}; got "
                    f"{controller!r}.",
                )
            merged = {
                **scenario.controllers.get(controller, {}),
                **_gain_table_of(controller, variant, source, ("variants", label)),
            }
        else:
            controller = label
            if controller not in CONTROLLERS:
                raise source.error(
                    (),
                    "controllers",
                    f"unknown controller {label!r}{closest(label, CONTROLLERS) or '.'} Choose from "
                    f"{list(CONTROLLERS)}, or define it as [variants.{label}] with controller = NAME.",
                )
            merged = dict(scenario.controllers.get(controller, {}))
        merged.update(_gain_table_of(controller, gains.get(label, {}), source, ("gains", label)))
        entries.append(ControllerEntry.make(label, controller, merged))
    extra = sorted((set(variants) | set(gains)) - set(names))
    if extra:
        raise source.error(
            ("gains" if extra[0] in gains else "variants",),
            extra[0],
            f"not in controllers = {names}; add it there or remove it.",
        )
    grid = _scenario_axes(scenario)
    grid.update({axis: value for axis, value in values["grid"].items() if value is not None})
    measurement = values["measurement"]
    if measurement is None and scenario.measurement is not None:
        measurement = {
            k: v for k, v in scenario.measurement.items() if k not in ("seed", "position_noise")
        }
    try:
        return SweepSpec(
            name=values["name"] or (path.stem if path else "sweep"),
            description=values["description"],
            scenario=scenario,
            duration=float(duration),
            controllers=tuple(entries),
            grid=grid,
            repeats=values["repeats"],
            seed=values["seed"],
            measurement=measurement,
            source=path,
        )
    except SchemaError:
        raise
    except NnsmcError as e:
        raise SchemaError(f"{path or 'sweep spec'}: {e}", path) from e


def _gain_table_of(
    controller: str, gains: dict[str, Any], source: Source, table: tuple[str, ...]
) -> dict[str, Any]:
    """A sweep's gain table of ``controller``: its constructor's keys and the RATE_SCALES."""
    if controller not in CONTROLLERS:
        raise source.error(
            table[:-1],
            table[-1],
            f"unknown controller {controller!r}; choose one of {list(CONTROLLERS)}.",
        )
    scales = {key: gains[key] for key in RATE_SCALES if key in gains}
    for key, value in scales.items():
        if controller != "nnsmc":
            raise source.error(
                table,
                key,
                f"only the nnsmc controller takes the learning-rate scales {list(RATE_SCALES)}.",
            )
        check_value(value, number(positive=True), source, table, key)
    rest = {key: value for key, value in gains.items() if key not in RATE_SCALES}
    checked = check_gains(controller, rest, source, table) if rest else {}
    return {**checked, **scales}


def _scenario_axes(scenario: Scenario) -> dict[str, tuple[float, ...]]:
    """Axis values that reproduce the base scenario: its payload step, no model error, no noise."""
    step = scenario.payload.step_time
    return {
        "payload_mass": (float(scenario.payload.masses.max()),),
        "payload_step_time": (0.0 if step is None else step,),
        "mass_scale": (1.0,),
        "length_scale": (1.0,),
        "friction_scale": (1.0,),
        "position_noise": (0.0,),
        **{axis: (1.0,) for axis in HYDRAULIC_AXES},
    }


def make_sweep(
    scenario: Scenario | str,
    controllers: Sequence[str | ControllerEntry],
    *,
    duration: float | None = None,
    grid: dict[str, list[float] | tuple[float, ...]] | None = None,
    name: str = "sweep",
    repeats: int = 1,
    seed: int = 0,
    measurement: dict[str, Any] | None = None,
) -> SweepSpec:
    """Build a sweep in code; axes left out of ``grid`` keep the scenario's values.

    Args:
        scenario: Base scenario, or its name or path.
        controllers: Registry names (with the scenario's gains) or :class:`ControllerEntry` objects.
        duration: Simulated time of each run [s]; the scenario's by default.
        grid: Values per axis of :data:`AXES`.
        name: Sweep name.
        repeats: Noise realizations per grid point.
        seed: Master seed.
        measurement: Base encoder options, see :class:`SweepSpec`.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    entries = tuple(
        entry
        if isinstance(entry, ControllerEntry)
        else ControllerEntry.make(entry, entry, scenario.controllers.get(entry, {}))
        for entry in controllers
    )
    axes = _scenario_axes(scenario)
    for axis, values in (grid or {}).items():
        axes[axis] = tuple(float(v) for v in values)
    return SweepSpec(
        name=name,
        description="",
        scenario=scenario,
        duration=float(scenario.duration if duration is None else duration),
        controllers=entries,
        grid=axes,
        repeats=repeats,
        seed=seed,
        measurement=measurement,
    )
