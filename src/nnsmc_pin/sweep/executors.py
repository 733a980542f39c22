"""Executors for a sweep: in the calling thread, or a local process pool that dies with its parent."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
import threading
import time

from nnsmc_pin.processes import die_with_parent
from nnsmc_pin.validation import check_scalar


class SerialExecutor(cf.Executor):
    """An executor that runs each task in the calling thread, at submission."""

    def __init__(self) -> None:
        self._lock = threading.Lock()

    def submit(self, fn, /, *args, **kwargs):
        """Run ``fn(*args, **kwargs)`` now, in this thread: a done future of its result or error."""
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
    """Initializer of each pool worker: Ctrl-C and SIGHUP are the parent's to handle; die with it."""
    # The terminal sends SIGINT (and SIGHUP when it closes) to the whole process group; the parent
    # stops the workers itself. SIGTERM stays: it is how the parent stops them (stop_workers).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    die_with_parent()  # killed when the forkserver exits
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
    context.set_forkserver_preload(["nnsmc_pin.sweep.execution"])
    _start_helpers_deaf_to_hangups()
    return cf.ProcessPoolExecutor(
        max_workers=workers, mp_context=context, initializer=_init_worker, initargs=(os.getpid(),)
    )


def _start_helpers_deaf_to_hangups() -> None:
    """Start multiprocessing's forkserver and resource tracker with SIGHUP ignored.

    A closed terminal sends SIGHUP to its whole process group. The two helpers ignore SIGINT and
    SIGTERM but not SIGHUP, so they died first: the sweep then printed the resource tracker's
    traceback ("process died unexpectedly, relaunching") under its own line. An ignored signal
    stays ignored across ``exec``, so helpers started here leave the hangup to the sweep's process.
    """
    from multiprocessing import forkserver, resource_tracker

    if threading.current_thread() is not threading.main_thread():  # no handler may be set there
        return
    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        resource_tracker.ensure_running()
        forkserver.ensure_running()
    finally:
        signal.signal(signal.SIGHUP, previous)


def stop_workers(executor: cf.Executor) -> None:
    """Terminate the processes of a local pool at once, losing the chunks they were running."""
    processes = getattr(executor, "_processes", None) or {}
    for process in list(processes.values()):
        if process.is_alive():
            process.terminate()
