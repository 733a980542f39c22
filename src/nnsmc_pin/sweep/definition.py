"""A sweep's definition, :class:`SweepSpec`: a base scenario, the controllers and the grid.

It is checked when built (in code by :func:`~nnsmc_pin.sweep.builder.make_sweep`, or from a file by
:func:`~nnsmc_pin.sweep.loading.load_sweep_spec`), and it expands into its runs
(:class:`~nnsmc_pin.sweep.sweep_run.SweepRun`) and the scenario, metric windows and encoder model of
each.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nnsmc_pin.controllers.registry import CONTROLLERS, make_controller
from nnsmc_pin.exceptions import ConfigurationError, NnsmcError
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.plant.measurement import MeasurementModel
from nnsmc_pin.scenario.scenario import Scenario, short_metric_window
from nnsmc_pin.schema import validate
from nnsmc_pin.sweep.axes import AXES, HYDRAULIC_AXES, check_axis
from nnsmc_pin.sweep.controller_entry import ControllerEntry
from nnsmc_pin.sweep.file_format import SWEEP_MEASUREMENT_SCHEMA
from nnsmc_pin.sweep.run_identity import derive_seed, digest, payload_fields, reference_fields
from nnsmc_pin.sweep.sweep_run import SweepRun
from nnsmc_pin.validation import check_scalar
from nnsmc_pin.work_bounds import MAX_PERIODS_PER_RUN, MAX_SWEEP_PERIODS, MAX_SWEEP_RUNS, check_work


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
        return digest(
            {
                "robot": s.robot,
                "dt": s.dt,
                "mode": s.mode,
                "substeps": s.substeps,
                "log_period": s.log_period,
                "integrator": s.integrator,
                "reference": reference_fields(s.reference),
                "payload": payload_fields(s.payload),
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

    def runs(self) -> list[SweepRun]:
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
                seed = derive_seed(self.seed, point, replicate, context) if noisy else 0
                runs.append(SweepRun(label, **point, replicate=replicate, seed=seed, context=context))
        return runs

    @property
    def size(self) -> int:
        """Number of runs."""
        return len(self.controllers) * self.repeats * math.prod(len(v) for v in self.grid.values())

    def run_scenario(self, run: SweepRun) -> Scenario:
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

    def run_windows(self, run: SweepRun) -> dict[str, tuple[float, float]] | None:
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

    def measurement_model(self, run: SweepRun) -> MeasurementModel | None:
        """The run's encoder model, or None when it reads the true state."""
        if not self.uses_measurement(run.position_noise):
            return None
        table = dict(self.measurement or {"counts_per_rev": None})
        return MeasurementModel(**table, position_noise=run.position_noise, seed=run.seed)


def check_sweep_work(spec: SweepSpec) -> None:
    """Refuse a sweep that asks for unbounded work, with the estimate (``nnsmc_pin.work_bounds``).

    Called before a sweep runs (after the check of its logs' memory, which names the memory a
    too-long run would need), not when the spec is made, so that a spec may be inspected.

    Raises:
        WorkTooLargeError: More control periods per run, runs, or control periods in all than
            the bounds.
    """
    grid = f"{len(spec.controllers)} controllers x {spec.repeats} repeats x grid " + " x ".join(
        str(len(values)) for values in spec.grid.values()
    )
    check_work(
        spec.duration / spec.scenario.dt,
        MAX_PERIODS_PER_RUN,
        "control periods per run",
        f"duration = {spec.duration:g} s at dt = {spec.scenario.dt:g} s",
        "shorten duration.",
    )
    check_work(spec.size, MAX_SWEEP_RUNS, "runs", grid, "take fewer values per axis or fewer repeats.")
    check_work(
        spec.size * spec.duration / spec.scenario.dt,
        MAX_SWEEP_PERIODS,
        "control periods",
        f"{spec.size} runs of {spec.duration:g} s at dt = {spec.scenario.dt:g} s",
        "take fewer runs or shorten duration.",
    )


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
        check_axis(axis, values)
    check_scalar(spec.duration, "duration", positive=True, unit="s")
    late = [t for t in spec.grid["payload_step_time"] if t >= spec.duration]
    if late:
        raise ConfigurationError(
            f"grid.payload_step_time: steps {late} s are not before the end of the run "
            f"(duration = {spec.duration} s)."
        )
    scenario = spec.scenario
    short = short_metric_window(scenario.windows, spec.duration, scenario.log_period or scenario.dt)
    if short is not None:
        raise ConfigurationError(
            f"duration: metric window {short[0]!r} of scenario {scenario.name!r} {short[1]} "
            f"(duration = {spec.duration} s); lengthen duration or change the window."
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
    check_scalar(spec.repeats, "repeats", integer=True, minimum=1, hint="It counts noise realizations.")
    check_scalar(spec.seed, "seed", integer=True, minimum=0)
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
