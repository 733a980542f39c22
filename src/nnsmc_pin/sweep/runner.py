"""Run a sweep through any :class:`concurrent.futures.Executor`, saving each run as it finishes.

Layout of a sweep directory::

    DIR/runs/<run_id>.json    one finished run: its parameters, status and metrics
    DIR/table.csv             the tidy table of all runs of the spec (see :mod:`.table`)

Each run file is written to a temporary file in the same folder and moved into place with
:func:`os.replace`, which is atomic: a crash leaves either the whole file or none. A run whose file
exists is not run again, so an interrupted sweep resumes where it stopped. The results are written
by the submitting process, so a remote executor (Dask) needs no shared file system.

A run that raises (:class:`SimulationDivergedError`, or anything else) is recorded with status
``"diverged"`` or ``"error"`` and its message; the sweep goes on.

With ``batched=True`` the runs that allow it are simulated in lockstep by
:func:`~nnsmc_pin.simulation.batch.simulate_batch`, one executor task per chunk of runs of one
controller (:func:`plan_batches`, :func:`execute_batch`); each run is still saved to its own file,
with the same content as the per-run path up to rounding.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from threading import Lock
from typing import Any, NamedTuple

from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.batched import has_batched_law
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError
from nnsmc_pin.metrics import METRICS_COLUMNS, metrics_rows
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.simulation.batch import simulate_batch
from nnsmc_pin.simulation.measurement import MeasurementModel
from nnsmc_pin.simulation.plant import Plant
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.scenario import Scenario
from nnsmc_pin.simulation.simulator import build_plant, simulate
from nnsmc_pin.sweep.record import RunRecord, write_atomic
from nnsmc_pin.sweep.spec import RunSpec, SweepSpec

METRIC_NAMES: tuple[str, ...] = METRICS_COLUMNS[3:]
"""Metrics of every run: ``rmse, max_abs, itae, effort, tv, chattering`` (:mod:`nnsmc_pin.metrics`)."""


class RunSetup(NamedTuple):
    """What one run simulates: its scenario, its controller on the nominal model, its plant.

    Attributes:
        scenario: The base scenario with the run's payload, friction and duration.
        controller: The controller, built on ``robot.perturbed(mass_scale, length_scale)`` (eq. 2).
        plant: The true robot with the run's payload schedule and friction.
        measurement: The run's encoder model, or None when it reads the true state.
    """

    scenario: Scenario
    controller: Controller
    plant: Plant
    measurement: MeasurementModel | None


def build_run(spec: SweepSpec, run: RunSpec) -> RunSetup:
    """The scenario, controller, plant and encoder model of one run."""
    scenario = spec.run_scenario(run)
    # Loaded per run (2 ms): RobotModel holds a Pinocchio data, so threads must not share one.
    robot = load_robot(scenario.robot)
    nominal = robot.perturbed(run.mass_scale, run.length_scale)
    entry = spec.entry(run.controller)
    controller = make_controller(
        entry.controller, nominal, scenario.dt, **entry.constructor_gains(scenario.dt, robot.nv)
    )
    return RunSetup(scenario, controller, build_plant(scenario, robot), spec.measurement_model(run))


def simulate_run(spec: SweepSpec, run: RunSpec) -> SimulationResult:
    """Simulate one run: the controller on the perturbed nominal model, the true plant.

    Returns:
        The :class:`~nnsmc_pin.simulation.result.SimulationResult`.
    """
    setup = build_run(spec, run)
    return simulate(
        setup.scenario,
        setup.controller,
        plant=setup.plant,
        measurement=False if setup.measurement is None else setup.measurement,
    )


def execute_run(spec: SweepSpec, run: RunSpec) -> RunRecord:
    """Run one point and compute its metrics; never raises for a failing simulation.

    Windows ``before`` / ``after`` split at the run's payload step time, also when the payload
    mass is 0, so that every run of a step time has the same windows.
    """
    start = time.perf_counter()
    try:
        result = simulate_run(spec, run)
        return _finished_record(run, result, start, 0.0)
    except Exception as e:  # noqa: BLE001 - a sweep records every failure and goes on
        return _failed_record(run, e, time.perf_counter() - start)


def execute_batch(spec: SweepSpec, runs: Sequence[RunSpec], num_threads: int = 1) -> list[RunRecord]:
    """Run several points of one controller in lockstep with :func:`simulate_batch`.

    Each run's controller, nominal model and plant are those of :func:`build_run`; the records
    equal those of :func:`execute_run` up to rounding (about 1e-12 relative), and a run that
    diverges is recorded as diverged while the others go on. Every run must be
    batchable (see :func:`plan_batches`). Each record's ``wall_time`` is its share of the batch.

    Args:
        spec: The sweep.
        runs: The runs, all on the spec's base scenario and duration.
        num_threads: Threads of the Pinocchio batch calls.

    Returns:
        One record per run, in order.
    """
    start = time.perf_counter()
    try:
        setups = [build_run(spec, run) for run in runs]
        batch = simulate_batch(
            setups[0].scenario,
            [setup.controller for setup in setups],
            plants=[setup.plant for setup in setups],
            num_threads=num_threads,
        )
    except Exception:  # noqa: BLE001 - each run alone then gets the record the scalar path gives it
        return [execute_run(spec, run) for run in runs]
    share = (time.perf_counter() - start) / len(runs)
    records = []
    for index, (run, result, error) in enumerate(zip(runs, batch.results, batch.errors)):
        metrics_start = time.perf_counter()
        if error is not None:
            records.append(_failed_record(run, _as_scalar_error(error, index), share))
            continue
        try:
            records.append(_finished_record(run, result, metrics_start, share))
        except Exception as e:  # noqa: BLE001 - as in execute_run
            records.append(_failed_record(run, e, share + time.perf_counter() - metrics_start))
    return records


def plan_batches(
    spec: SweepSpec, runs: Sequence[RunSpec], batch_size: int
) -> tuple[list[list[RunSpec]], list[RunSpec]]:
    """Split runs into lockstep batches and runs for the scalar path.

    A run can be batched when it reads the true state (no encoder model) and its controller has a
    batched law (:func:`~nnsmc_pin.controllers.batched.has_batched_law`). Batchable runs are
    grouped by controller label (all runs of a spec share its base scenario and duration) into
    near-equal chunks of at most ``batch_size``.

    Returns:
        ``(batches, singles)``: the chunks, in the order of ``runs`` within each, and the rest.
    """
    if batch_size < 1:
        raise ConfigurationError(f"batch_size must be >= 1, got {batch_size}.")
    supported = {label for label in spec.labels if _has_batched_law(spec, label)}
    by_label: dict[str, list[RunSpec]] = {}
    singles = []
    for run in runs:
        if run.controller in supported and not spec.uses_measurement(run.position_noise):
            by_label.setdefault(run.controller, []).append(run)
        else:
            singles.append(run)
    batches = []
    for group in by_label.values():
        count = math.ceil(len(group) / batch_size)
        size, extra = divmod(len(group), count)
        first = 0
        for i in range(count):
            last = first + size + (i < extra)
            batches.append(group[first:last])
            first = last
    return batches, singles


def _has_batched_law(spec: SweepSpec, label: str) -> bool:
    # The class, sensitivity and adaptation law of a controller do not depend on the model error.
    robot = load_robot(spec.scenario.robot)
    entry = spec.entry(label)
    dt = spec.scenario.dt
    return has_batched_law(
        make_controller(entry.controller, robot, dt, **entry.constructor_gains(dt, robot.nv))
    )


def _as_scalar_error(error: SimulationDivergedError, index: int) -> SimulationDivergedError:
    """The batch's divergence in the scalar path's words: without the ``"Run <index>: "`` prefix.

    The index is the run's column in its batch, which means nothing in a sweep's records.
    """
    message = str(error)
    prefix = f"Run {index}: "
    if message.startswith(prefix):
        message = message[len(prefix) :]
        message = message[:1].upper() + message[1:]
    return SimulationDivergedError(
        message,
        getattr(error, "time", None),
        getattr(error, "joint", None),
        getattr(error, "signal", None),
    )


def _finished_record(run: RunSpec, result: SimulationResult, start: float, extra: float) -> RunRecord:
    step = run.payload_step_time if run.payload_step_time > 0.0 else None
    rows = metrics_rows([result], step_time=step)
    metrics = tuple(
        (row.joint, row.window, name, float(getattr(row, name))) for row in rows for name in METRIC_NAMES
    )
    return RunRecord(run, "ok", metrics=metrics, wall_time=extra + time.perf_counter() - start)


def _failed_record(run: RunSpec, error: Exception, wall_time: float) -> RunRecord:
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


class SerialExecutor(cf.Executor):
    """An executor that runs each task in the calling thread, at submission."""

    def __init__(self) -> None:
        self._lock = Lock()

    def submit(self, fn, /, *args, **kwargs):  # noqa: D102
        future: cf.Future = cf.Future()
        with self._lock:
            future.set_running_or_notify_cancel()
            try:
                future.set_result(fn(*args, **kwargs))
            except BaseException as e:  # noqa: BLE001 - delivered through the future
                future.set_exception(e)
        return future


def local_executor(workers: int | None = None) -> cf.Executor:
    """A process pool of ``workers`` processes (all cores by default); in-process for 1 worker.

    The workers fork from a ``forkserver`` that has already imported the simulator, which is cheap
    and safe even when the parent runs threads (a Dask client, for example).
    """
    workers = (os.cpu_count() or 1) if workers is None else workers
    if workers < 1:
        raise ConfigurationError(f"workers must be >= 1, got {workers}.")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["nnsmc_pin.sweep.runner"])
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=context)


def run_path(out: Path, run: RunSpec) -> Path:
    """File of a finished run."""
    return out / "runs" / f"{run.run_id}.json"


def load_record(out: Path, run: RunSpec) -> RunRecord | None:
    """The saved record of ``run``, or None if it has not finished (or its file is unreadable)."""
    path = run_path(out, run)
    try:
        record = RunRecord.from_json(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return record if record.run == run else None


OnRun = Callable[[RunRecord, int, int], None]
"""Called after each finished run is saved, with ``(record, runs done, total runs)``."""


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did.

    Attributes:
        records: Every run's record, in the spec's order.
        executed: Runs computed by this call (the others were loaded from disk).
        elapsed: Wall-clock time of this call [s].
    """

    records: list[RunRecord]
    executed: int
    elapsed: float

    @property
    def runs_per_second(self) -> float:
        """Runs computed per second of wall time by this call."""
        return self.executed / self.elapsed if self.elapsed > 0 else math.nan


def run_sweep(
    spec: SweepSpec,
    out: str | os.PathLike[str],
    executor: cf.Executor | None = None,
    *,
    workers: int | None = None,
    on_run: OnRun | None = None,
    progress: bool = False,
    max_pending: int | None = None,
    retry_failed: bool = False,
    batched: bool = False,
    batch_size: int = 64,
) -> SweepOutcome:
    """Run every run of ``spec`` that has no saved result under ``out``.

    Args:
        spec: The sweep.
        out: Sweep directory; results go to ``out/runs``.
        executor: Where to run; a local process pool of ``workers`` processes when None (shut down
            afterwards). A given executor is left open.
        workers: Processes of the default pool; all cores when None.
        on_run: Callback after each saved run. An exception it raises (``KeyboardInterrupt``
            included) stops the sweep: runs not started are cancelled, the ones already finished
            are saved, and the exception propagates. Rerun to resume.
        progress: Draw a progress bar with the estimated time left on standard error.
        max_pending: Runs submitted ahead of the results; bounds the work lost to an
            interruption. Default four per worker, or 64 for a given executor.
        retry_failed: Run again the runs saved as diverged or failed.
        batched: Simulate the runs that allow it in lockstep (:func:`execute_batch`), one task
            of up to ``batch_size`` runs of one controller each; the other runs (encoder noise,
            controllers without a batched law) go one task per run as usual. Each task counts
            once in ``max_pending``; a batch's runs are saved when the whole batch finishes.
        batch_size: Most runs per batch.

    Returns:
        The records of all runs, in the order of :meth:`SweepSpec.runs`.
    """
    start = time.perf_counter()
    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    runs = spec.runs()
    saved: dict[str, RunRecord] = {}
    todo: list[RunSpec] = []
    for run in runs:
        record = load_record(out, run)
        if record is None or (retry_failed and record.status != "ok"):
            todo.append(run)
        else:
            saved[run.run_id] = record
    own = executor is None
    if todo and own:
        workers = min(workers or os.cpu_count() or 1, len(todo))
        executor = SerialExecutor() if workers == 1 else local_executor(workers)
    window = max_pending or (4 * (workers or 1) if own else 64)
    bar = _Bar(len(runs), len(saved)) if progress else None
    executed = 0
    pending: set[cf.Future] = set()
    tasks: list[tuple[Callable[..., Any], object]] = []
    singles = todo
    if batched and todo:
        batches, singles = plan_batches(spec, todo, batch_size)
        # The large tasks first, so that the workers finish together.
        tasks += [(execute_batch, batch) for batch in batches]
    tasks += [(execute_run, run) for run in singles]
    queue = iter(tasks)

    def save(record: RunRecord) -> None:
        nonlocal executed
        write_atomic(run_path(out, record.run), record.to_json())
        saved[record.run.run_id] = record
        executed += 1

    try:
        _fill(pending, queue, window, executor, spec)
        while pending:
            done, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for future in done:
                pending.discard(future)
                for record in _records(future.result()):
                    save(record)
                    if bar is not None:
                        bar.run_done(record)
                    if on_run is not None:
                        on_run(record, len(saved), len(runs))
            _fill(pending, queue, window, executor, spec)
    except BaseException:
        for future in pending:
            future.cancel()
        for future in pending:
            if future.done() and not future.cancelled() and future.exception() is None:
                for record in _records(future.result()):
                    save(record)
        raise
    finally:
        if bar is not None:
            bar.close()
        if own and executor is not None:
            executor.shutdown(wait=True, cancel_futures=True)
    return SweepOutcome([saved[run.run_id] for run in runs], executed, time.perf_counter() - start)


def _fill(
    pending: set[cf.Future],
    queue: Iterator[tuple[Callable[..., Any], object]],
    window: int,
    executor,
    spec: SweepSpec,
) -> None:
    while len(pending) < window:
        task = next(queue, None)
        if task is None:
            return
        fn, work = task
        pending.add(executor.submit(fn, spec, work))


def _records(result: RunRecord | list[RunRecord]) -> list[RunRecord]:
    """The records of a finished task: one run, or a batch."""
    return result if isinstance(result, list) else [result]


class _Bar:
    """Runs done, diverged count and time left, on standard error."""

    def __init__(self, total: int, skipped: int):
        import sys

        self.stream = sys.stderr
        self.total, self.done, self.skipped = total, skipped, skipped
        self.failed = 0
        self.start = time.monotonic()
        self._draw()

    def run_done(self, record: RunRecord) -> None:
        self.done += 1
        self.failed += record.status != "ok"
        self._draw()

    def _draw(self) -> None:
        computed = self.done - self.skipped
        elapsed = time.monotonic() - self.start
        left = self.total - self.done
        eta = f"{elapsed / computed * left:7.1f} s left" if computed else "    ? s left"
        width = 30
        filled = int(round(width * self.done / max(self.total, 1)))
        self.stream.write(
            f"\r[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} runs "
            f"({self.failed} failed) {eta}"
        )
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()
