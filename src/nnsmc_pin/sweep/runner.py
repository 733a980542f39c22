"""Run a sweep through any :class:`concurrent.futures.Executor`, saving each run as it finishes.

Layout of a sweep directory::

    DIR/runs/<run_id>.json    one finished run: its parameters, status and metrics
    DIR/table.csv             the tidy table of all runs of the spec (see :mod:`.table`)

Each run file is written to a temporary file in the same folder and moved into place with
:func:`os.replace`, which is atomic: a crash leaves either the whole file or none. A run whose file
exists is not run again, so an interrupted sweep resumes where it stopped, unless another version
of the code made it (each record keeps ``nnsmc_pin.version.code_fingerprint()``): that one is run
again. The results are written
by the submitting process, so a remote executor (Dask) needs no shared file system.

A run that raises is recorded with status ``"diverged"`` or ``"error"`` and its message; the
sweep goes on.

Runs go to the executor in chunks (:func:`~.execution.plan_chunks`,
:func:`~.execution.execute_chunk`); each run is still saved to its own file, with the content a run
alone gives. The executors of a local machine are :mod:`.executors`'.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.simulation.simulator import ENGINES
from nnsmc_pin.sweep.definition import SweepSpec, check_sweep_work
from nnsmc_pin.sweep.execution import execute_chunk, plan_chunks
from nnsmc_pin.sweep.executors import SerialExecutor, check_workers, local_executor, stop_workers
from nnsmc_pin.sweep.record import RunRecord
from nnsmc_pin.sweep.sweep_run import SweepRun
from nnsmc_pin.validation import check_scalar
from nnsmc_pin.version import code_fingerprint
from nnsmc_pin.whole_files import write_text_whole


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
    announce: Callable[[str], None] | None = print,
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
        announce: Where to say that saved runs made by another version of the code
            (``nnsmc_pin.version.code_fingerprint()``, kept in each record) are computed again;
            None says nothing.

    Returns:
        The records of all runs, in the order of :meth:`SweepSpec.runs`.
    """
    if engine not in ENGINES:
        raise ConfigurationError(f"engine must be one of {list(ENGINES)}, got {engine!r}.")
    check_sweep_work(spec)
    workers = check_workers(workers)
    if max_pending is not None:
        check_scalar(max_pending, "max_pending", integer=True, minimum=1, alternative="or None")
    start = time.perf_counter()
    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    runs = spec.runs()
    saved: dict[str, RunRecord] = {}
    todo: list[SweepRun] = []
    code = code_fingerprint()
    other_code: dict[str, int] = {}
    for run in runs:
        record = load_record(out, run)
        if record is not None and record.code != code:
            # Made by another build: its numbers need not be this code's.
            other_code[record.code or "unrecorded"] = other_code.get(record.code or "unrecorded", 0) + 1
            record = None
        if record is None or (retry_failed and record.status != "ok"):
            todo.append(run)
        else:
            saved[run.run_id] = record
    if other_code and announce is not None:
        builds = ", ".join(f"{count} by {name}" for name, count in sorted(other_code.items()))
        announce(
            f"{sum(other_code.values())} saved runs were computed by another version of the code "
            f"({builds}; this is {code}) and are computed again."
        )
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
        record = replace(record, code=code)
        write_text_whole(run_path(out, record.run), record.to_json())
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
        if not own:  # another's executor (Dask): the chunks not started are dropped
            for future in pending:
                future.cancel()
        for future in pending:
            if future.done() and not future.cancelled() and future.exception() is None:
                for record in future.result():
                    save(record)
        if own and executor is not None:
            # An interrupted sweep stops now, not after the running chunks. Its own pool's futures
            # are not cancelled first: the pool marks every pending future broken when its
            # workers die, and in Python 3.11 that raises InvalidStateError in the pool's thread
            # (a traceback on the terminal) for a future already cancelled.
            stop_workers(executor)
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
