"""Executing sweep runs: one run, or a chunk of runs in one native batch, into run records.

The runs of a chunk that the compiled kernel supports are simulated by one native batch call, the
others one by one on the Python engine; each run gets the record a run alone gives. A run that
raises (:class:`SimulationDivergedError`, or anything else) is recorded with status
``"diverged"`` or ``"error"`` and its message.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import NamedTuple

from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import SimulationDivergedError
from nnsmc_pin.metrics import METRICS_COLUMNS, empty_windows, metrics_rows
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.plant.measurement import MeasurementModel
from nnsmc_pin.plant.plant import Plant
from nnsmc_pin.scenario.scenario import Scenario
from nnsmc_pin.simulation.resolved_run import SimulationSpec, build_plant, resolve_run
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import EngineChoice, execute, execute_many, plan
from nnsmc_pin.studies.experiment import with_nominal
from nnsmc_pin.sweep.definition import SweepSpec
from nnsmc_pin.sweep.record import RunRecord
from nnsmc_pin.sweep.sweep_run import SweepRun
from nnsmc_pin.validation import check_scalar

METRIC_NAMES: tuple[str, ...] = METRICS_COLUMNS[3:]
"""Metrics of every run: ``rmse, max_abs, itae, effort, tv, chattering`` (:mod:`nnsmc_pin.metrics`)."""


class RunSetup(NamedTuple):
    """What one run simulates: its scenario, its controller on the nominal model, its plant.

    Attributes:
        scenario: The base scenario with the run's payload, friction and duration.
        controller: The controller, built on the run's nominal model (eq. 2).
        plant: The true robot with the run's payload schedule and friction.
        measurement: The run's encoder model, or None when it reads the true state.
    """

    scenario: Scenario
    controller: Controller
    plant: Plant
    measurement: MeasurementModel | None

    def resolve(self) -> SimulationSpec:
        """The run as a validated :class:`~nnsmc_pin.simulation.simulator.SimulationSpec`."""
        self.controller.reset()
        spec = resolve_run(
            self.scenario,
            self.controller,
            plant=self.plant,
            measurement=False if self.measurement is None else self.measurement,
        )
        return with_nominal(spec, self.scenario)


def build_run(spec: SweepSpec, run: SweepRun) -> RunSetup:
    """The scenario, controller, plant and encoder model of one run."""
    scenario = spec.run_scenario(run)
    # Loaded per run (2 ms): RobotModel holds a Pinocchio data, so threads must not share one.
    robot = load_robot(scenario.robot)
    nominal = scenario.nominal_robot(robot)
    entry = spec.entry(run.controller)
    controller = make_controller(
        entry.controller, nominal, scenario.dt, **entry.constructor_gains(scenario.dt, robot.nv)
    )
    return RunSetup(scenario, controller, build_plant(scenario, robot), spec.measurement_model(run))


def simulate_run(spec: SweepSpec, run: SweepRun, engine: str = "auto") -> SimulationResult:
    """Simulate one run: the controller on the perturbed nominal model, the true plant.

    Returns:
        The :class:`~nnsmc_pin.simulation.result.SimulationResult`.
    """
    return execute(build_run(spec, run).resolve(), engine)


def execute_run(spec: SweepSpec, run: SweepRun, engine: str = "auto") -> RunRecord:
    """Run one point and compute its metrics; never raises for a failing simulation.

    The metric windows are the run's :meth:`SweepSpec.run_windows`: the same for every run of a
    step time, also when its payload mass is 0.
    """
    start = time.perf_counter()
    try:
        result = simulate_run(spec, run, engine)
        return _finished_record(run, result, start, 0.0, spec.run_windows(run))
    except Exception as e:  # noqa: BLE001 - a sweep records every failure and goes on
        return _failed_record(run, e, time.perf_counter() - start)


def execute_chunk(
    spec: SweepSpec, runs: Sequence[SweepRun], engine: str = "auto", threads: int = 1
) -> list[RunRecord]:
    """Run several points; those the kernel supports in one native batch call.

    The records equal those of :func:`execute_run` one by one: the batch runs each point in
    its own workspace with the same arithmetic. A run that diverges is recorded as diverged while
    the others go on. Each record's ``wall_time`` is its share of the batch.

    Args:
        spec: The sweep.
        runs: The points.
        engine: As for :func:`~nnsmc_pin.simulation.simulator.simulate`; runs that need the
            Python engine go one by one.
        threads: Threads of the native batch.

    Returns:
        One record per run, in order.
    """
    start = time.perf_counter()
    records: dict[int, RunRecord] = {}
    resolved: dict[int, EngineChoice] = {}
    for index, run in enumerate(runs):
        try:
            resolved[index] = plan(build_run(spec, run).resolve(), engine)  # the record, once
        except Exception as e:  # noqa: BLE001 - as in execute_run
            records[index] = _failed_record(run, e, time.perf_counter() - start)
    try:
        outcomes = execute_many(list(resolved.values()), engine, threads)
    except Exception:  # noqa: BLE001 - a refused batch: each run alone gets its own record
        return [
            records[i] if i in records else execute_run(spec, runs[i], engine) for i in range(len(runs))
        ]
    share = (time.perf_counter() - start) / max(len(resolved), 1)
    for index, outcome in zip(resolved, outcomes):
        metrics_start = time.perf_counter()
        run = runs[index]
        if isinstance(outcome, SimulationDivergedError):
            records[index] = _failed_record(run, outcome, share)
            continue
        try:
            records[index] = _finished_record(run, outcome, metrics_start, share, spec.run_windows(run))
        except Exception as e:  # noqa: BLE001 - as in execute_run
            records[index] = _failed_record(run, e, share + time.perf_counter() - metrics_start)
    return [records[index] for index in range(len(runs))]


def plan_chunks(runs: Sequence[SweepRun], chunk_size: int) -> list[list[SweepRun]]:
    """Split runs into near-equal chunks of at most ``chunk_size``, in order."""
    chunk_size = check_scalar(chunk_size, "chunk_size", integer=True, minimum=1)
    if not runs:
        return []
    count = math.ceil(len(runs) / chunk_size)
    size, extra = divmod(len(runs), count)
    chunks, first = [], 0
    for i in range(count):
        last = first + size + (i < extra)
        chunks.append(list(runs[first:last]))
        first = last
    return chunks


def _finished_record(
    run: SweepRun,
    result: SimulationResult,
    start: float,
    extra: float,
    windows: dict[str, tuple[float, float]] | None = None,
) -> RunRecord:
    # The windows of compare: from the logged payload (a ramp's end) or the scenario's own. A
    # window too short for metrics has NaN values; the record says why, for table.csv.
    rows = metrics_rows([result], windows=windows, warn=False)
    empty = tuple(empty_windows(result, windows=windows).items())
    metrics = tuple(
        (row.joint, row.window, name, float(getattr(row, name))) for row in rows for name in METRIC_NAMES
    )
    return RunRecord(
        run, "ok", metrics=metrics, wall_time=extra + time.perf_counter() - start, empty_windows=empty
    )


def _failed_record(run: SweepRun, error: Exception, wall_time: float) -> RunRecord:
    if isinstance(error, SimulationDivergedError):
        when = getattr(error, "time", None)
        return RunRecord(
            run,
            "diverged",
            f"{type(error).__name__}: {error}",
            None if when is None else float(when),
            wall_time=wall_time,
        )
    return RunRecord(run, "error", f"{type(error).__name__}: {error}", wall_time=wall_time)
