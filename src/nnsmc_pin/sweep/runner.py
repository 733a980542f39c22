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

Runs go to the executor in chunks (:func:`plan_chunks`, :func:`execute_chunk`): the runs of a
chunk that the compiled kernel supports are simulated by one native batch call, the others one by
one on the Python engine; each run is still saved to its own file, with the content a run alone
gives.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError
from nnsmc_pin.metrics import METRICS_COLUMNS, metrics_rows
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.simulation.experiment import with_nominal
from nnsmc_pin.simulation.measurement import MeasurementModel
from nnsmc_pin.simulation.plant import Plant
from nnsmc_pin.simulation.resolved_run import SimulationSpec, build_plant, resolve_run
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.scenario import Scenario
from nnsmc_pin.simulation.simulator import ENGINES, choose_engine, execute, execute_many
from nnsmc_pin.sweep.definition import SweepSpec
from nnsmc_pin.sweep.record import RunRecord, write_atomic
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
    resolved: dict[int, SimulationSpec] = {}
    for index, run in enumerate(runs):
        try:
            resolved[index] = build_run(spec, run).resolve()
            choose_engine(resolved[index], engine)
        except Exception as e:  # noqa: BLE001 - as in execute_run
            resolved.pop(index, None)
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
    # The windows of compare: from the logged payload (a ramp's end) or the scenario's own.
    rows = metrics_rows([result], windows=windows)
    metrics = tuple(
        (row.joint, row.window, name, float(getattr(row, name))) for row in rows for name in METRIC_NAMES
    )
    return RunRecord(run, "ok", metrics=metrics, wall_time=extra + time.perf_counter() - start)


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


class SerialExecutor(cf.Executor):
    """An executor that runs each task in the calling thread, at submission."""

    def __init__(self) -> None:
        self._lock = threading.Lock()

    def submit(self, fn, /, *args, **kwargs):  # noqa: D102
        future: cf.Future = cf.Future()
        with self._lock:
            future.set_running_or_notify_cancel()
            try:
                future.set_result(fn(*args, **kwargs))
            except BaseException as e:  # noqa: BLE001 - delivered through the future
                future.set_exception(e)
        return future


def check_workers(workers: object) -> int | None:
    """Return ``workers`` if it is None (all cores) or an integer >= 1.

    Raises:
        ConfigurationError: ``workers`` is 0, negative or not an integer. 0 never means "all
            cores": pass None for that.
    """
    if workers is None:
        return None
    return check_scalar(
        workers,
        "workers",
        integer=True,
        minimum=1,
        alternative=f"or None for all {os.cpu_count() or 1} cores",
    )


PARENT_POLL_PERIOD = 0.2
"""How often a worker checks that its parent is alive [s]."""


def _watch_parent(parent: int, main: int) -> None:
    """Exit this worker as soon as its parent (the forkserver) or the sweep's process is gone.

    A worker blocks reading the task queue, whose write end the other workers hold too, so it never
    sees an end of file when the sweep's process is killed (``kill -9``); without this watch it
    would idle forever as an orphan.
    """
    while True:
        time.sleep(PARENT_POLL_PERIOD)
        if os.getppid() != parent or not _process_alive(main):
            os._exit(1)


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a killed parent stays a zombie until its own parent reaps it
        with open(f"/proc/{pid}/stat", encoding="ascii") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _init_worker(main: int) -> None:
    """Initializer of each pool worker: Ctrl-C is the parent's to handle, and die with the parent."""
    # The terminal sends SIGINT to the whole process group; the parent stops the workers itself.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG: killed when the forkserver exits
        except (OSError, AttributeError):
            pass
    threading.Thread(
        target=_watch_parent, args=(os.getppid(), main), daemon=True, name="nnsmc-parent-watch"
    ).start()


def local_executor(workers: int | None = None) -> cf.Executor:
    """A process pool of ``workers`` processes (all cores by default); in-process for 1 worker.

    The workers fork from a ``forkserver`` that has already imported the simulator, which is cheap
    and safe even when the parent runs threads (a Dask client, for example). They ignore SIGINT
    (the parent handles Ctrl-C and stops them) and exit within :data:`PARENT_POLL_PERIOD` when the
    parent dies, even by ``kill -9``.

    Raises:
        ConfigurationError: ``workers`` is not None or an integer >= 1.
    """
    workers = check_workers(workers) or os.cpu_count() or 1
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["nnsmc_pin.sweep.runner"])
    return cf.ProcessPoolExecutor(
        max_workers=workers, mp_context=context, initializer=_init_worker, initargs=(os.getpid(),)
    )


def stop_workers(executor: cf.Executor) -> None:
    """Terminate the processes of a local pool at once, losing the chunks they were running."""
    processes = getattr(executor, "_processes", None) or {}
    for process in list(processes.values()):
        if process.is_alive():
            process.terminate()


def run_path(out: Path, run: SweepRun) -> Path:
    """File of a finished run."""
    return out / "runs" / f"{run.run_id}.json"


def load_record(out: Path, run: SweepRun) -> RunRecord | None:
    """The saved record of ``run``, or None if it has not finished (or its file is unreadable)."""
    path = run_path(out, run)
    try:
        record = RunRecord.from_json(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return record if record.run == run else None


DEFAULT_CHUNK_SIZE = 8
"""Runs per executor task of :func:`run_sweep`; a worker holds the logs of one chunk at a time."""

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
    engine: str = "auto",
    chunk_size: int = DEFAULT_CHUNK_SIZE,
) -> SweepOutcome:
    """Run every run of ``spec`` that has no saved result under ``out``.

    Args:
        spec: The sweep.
        out: Sweep directory; results go to ``out/runs``.
        executor: Where to run; a local process pool of ``workers`` processes when None (shut down
            afterwards). A given executor is left open.
        workers: Processes of the default pool; all cores when None. 0 is an error.
        on_run: Callback after each saved run. An exception it raises (``KeyboardInterrupt``
            included) stops the sweep: runs not started are cancelled, the ones already finished
            are saved, and the exception propagates. Rerun to resume.
        progress: Draw a progress bar with the estimated time left on standard error.
        max_pending: Runs submitted ahead of the results; bounds the work lost to an
            interruption. Default four per worker, or 64 for a given executor.
        retry_failed: Run again the runs saved as diverged or failed.
        engine: As for :func:`~nnsmc_pin.simulation.simulator.simulate`: ``"auto"`` runs what
            the kernel supports natively and the rest on the Python engine.
        chunk_size: Most runs per executor task (:func:`execute_chunk`). Each task counts once
            in ``max_pending``; a chunk's runs are saved when the whole chunk finishes, so an
            interruption loses at most one chunk per worker.

    Returns:
        The records of all runs, in the order of :meth:`SweepSpec.runs`.
    """
    if engine not in ENGINES:
        raise ConfigurationError(f"engine must be one of {list(ENGINES)}, got {engine!r}.")
    workers = check_workers(workers)
    if max_pending is not None:
        check_scalar(max_pending, "max_pending", integer=True, minimum=1, alternative="or None")
    start = time.perf_counter()
    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    runs = spec.runs()
    saved: dict[str, RunRecord] = {}
    todo: list[SweepRun] = []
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
    window = max_pending or (4 * (workers or 1) if own else 16)
    bar = _progress_bar(len(runs), len(saved)) if progress else None
    failed = 0
    executed = 0
    pending: set[cf.Future] = set()
    queue = iter(plan_chunks(todo, chunk_size))

    def save(record: RunRecord) -> None:
        nonlocal executed
        write_atomic(run_path(out, record.run), record.to_json())
        saved[record.run.run_id] = record
        executed += 1

    try:
        _fill(pending, queue, window, executor, spec, engine)
        while pending:
            done, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for future in done:
                pending.discard(future)
                records = future.result()
                for record in records:  # the whole chunk is saved before any callback can stop us
                    save(record)
                for index, record in enumerate(records):
                    if bar is not None:
                        failed += record.status != "ok"
                        bar.set_postfix_str(f"{failed} failed", refresh=False)
                        bar.update(1)
                    if on_run is not None:
                        on_run(record, len(saved) - len(records) + index + 1, len(runs))
            _fill(pending, queue, window, executor, spec, engine)
    except BaseException:
        for future in pending:
            future.cancel()
        for future in pending:
            if future.done() and not future.cancelled() and future.exception() is None:
                for record in future.result():
                    save(record)
        if own and executor is not None:
            stop_workers(executor)  # an interrupted sweep stops now, not after the running chunks
        raise
    finally:
        if bar is not None:
            bar.close()
        if own and executor is not None:
            executor.shutdown(wait=True, cancel_futures=True)
    return SweepOutcome([saved[run.run_id] for run in runs], executed, time.perf_counter() - start)


def _fill(
    pending: set[cf.Future],
    queue: Iterator[list[SweepRun]],
    window: int,
    executor,
    spec: SweepSpec,
    engine: str,
) -> None:
    while len(pending) < window:
        chunk = next(queue, None)
        if chunk is None:
            return
        pending.add(executor.submit(execute_chunk, spec, chunk, engine))


def _progress_bar(total: int, skipped: int) -> Any:
    """A tqdm bar on standard error: runs done of ``total`` (``skipped`` already saved), time left."""
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=skipped,
        unit="run",
        desc="sweep",
        dynamic_ncols=True,
        postfix="0 failed",
        smoothing=0.1,
        leave=False,  # erased when done or interrupted: the summary or the interruption line follows
    )
