"""The native engine: a :class:`SimulationSpec` executed by the compiled kernel ``nnsmc_pin._core``.

The kernel (C++17 on the Pinocchio of the ``pin`` wheel, bound with nanobind; sources in
``src/cpp/nnsmc/``, a header per concept named as its Python twin) runs a whole closed loop with
the GIL released: reference, plant (``aba`` of the true model per payload level, friction),
controller, integrator, measurement model, divergence detection and logging into preallocated
arrays. It is an implementation of the Python loop (:func:`~.python_engine.run_python`), which stays
the specification: ``tests/test_native.py`` holds the two equal to 1e-9 for every registered
controller and both modes.

What crosses the boundary is declared once per part: each built-in part returns its kernel record
from its own ``kernel_spec()`` (:mod:`nnsmc_pin.boundary`), :func:`~.run_record.kernel_run`
gathers them into a :class:`~.run_record.RunSpec` record, and the copier moves it into the
kernel's structs by name. So the engine choice follows from what a run contains: a part without
a kernel twin (a user's class, a subclass of a built-in) or a field the kernel does not declare
makes :func:`unsupported` give the reason, ``auto`` run the Python loop and ``native`` refuse.
The adapted states come back as named structs (``controllers/registry.hpp``'s
``ControllerState``) into the controller's ``restore_state``.

The models the runs share read-only are :mod:`~.kernel_models`'s, each run with its own
``pinocchio::Data`` or generated workspace; whether the kernel imports is
:mod:`~.compiled_kernel`'s. This module runs the prepared records, on a pool of threads, and
hands each result and adapted state back.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, get_type_hints

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.boundary import from_kernel, to_kernel
from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.exceptions import ConfigurationError, KernelUnsupported, SimulationDivergedError
from nnsmc_pin.plant.dormand_prince import DormandPrince45
from nnsmc_pin.plant.hydraulics.plant import SIGNALS, HydraulicPlant, HydraulicState
from nnsmc_pin.plant.integrators import IntegrationStats
from nnsmc_pin.plant.rosenbrock import Rosenbrock2
from nnsmc_pin.simulation.compiled_kernel import (  # noqa: F401 - the engine's public face
    _IMPORT_ERROR,
    _core,
    available,
    kernel_build,
    warn_unavailable,
)
from nnsmc_pin.simulation.hints import PYTHON_ENGINE
from nnsmc_pin.simulation.kernel_models import ModelParser, floor, native_model, run_dynamics  # noqa: F401
from nnsmc_pin.simulation.resolved_run import SimulationSpec
from nnsmc_pin.simulation.result import SimulationResult, record_engine
from nnsmc_pin.simulation.run_log import RunLog, assemble_result
from nnsmc_pin.simulation.run_record import (  # noqa: F401
    ContinuousDrive,
    ControllerSpec,
    HydraulicDrive,
    RigidBodyTerms,
    RunSpec,
    SampledTorqueDrive,
    kernel_run,
    native_reference,
)
from nnsmc_pin.validation import check_scalar

BATCH = 32
"""Runs per kernel call in :func:`run_many`: bounds the memory of the logs in flight."""

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class PreparedRun:
    """A run the kernel can execute: its kernel struct, from its record built once (:func:`prepare`).

    Not a kernel record: what the engine choice hands to :func:`run_many`, so that no part is
    asked for its record twice. The Python record is not kept (the struct holds a copy of its
    arrays, the measurement noise tables included).

    Attributes:
        spec: The run.
        dynamics: The record's ``dynamics``, which the run's result records.
        native: The kernel's ``RunSpec``.
    """

    spec: SimulationSpec
    dynamics: str
    native: Any


def unsupported(spec: SimulationSpec) -> str | None:
    """Why the kernel cannot run ``spec``, or None when it can.

    Decided from what the run contains: every part must have a kernel twin declared by its own
    class, and every record field a struct field of the same name (:mod:`nnsmc_pin.boundary`).
    This prepares the run to find out, as :func:`prepare` does (an engine choice calls that
    instead, and keeps what it built for the run): it may generate and compile the models'
    generated dynamics, and warns once if it falls back to Pinocchio's algorithms.

    Raises:
        GeneratedDynamicsError: ``dynamics="generated"`` and a model's library does not build.
    """
    if _IMPORT_ERROR is not None:
        return _IMPORT_ERROR
    try:
        prepare(spec)
    except KernelUnsupported as e:
        return str(e)
    return None


def prepare(spec: SimulationSpec) -> PreparedRun:
    """The kernel's record of ``spec`` and its struct, each built once, for :func:`run_many`.

    Raises:
        KernelUnsupported: A part without a kernel twin or a field the kernel lacks (named), or
            the kernel does not import.
        GeneratedDynamicsError: ``dynamics="generated"`` and a model's library does not build.
    """
    if _IMPORT_ERROR is not None:
        raise KernelUnsupported(_IMPORT_ERROR)
    record = kernel_run(spec)
    dynamics = record.dynamics.value
    return PreparedRun(spec, dynamics, to_kernel(record, _core, ModelParser(dynamics)))


def run(spec: SimulationSpec, progress: Callable[[float], None] | None = None) -> SimulationResult:
    """Execute ``spec`` on the kernel; the controller keeps its final adapted state.

    ``progress`` is called with the completed fraction as in :func:`run_many`.

    Raises:
        ConfigurationError: The kernel does not support ``spec`` (see :func:`unsupported`).
        SimulationDivergedError: As :func:`~nnsmc_pin.simulation.simulator.simulate`.
    """
    result = run_many([spec], threads=1, progress=progress)[0]
    if isinstance(result, SimulationDivergedError):
        raise result
    return result


def run_many(
    specs: Sequence[SimulationSpec | PreparedRun],
    threads: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> list[SimulationResult | SimulationDivergedError]:
    """Execute many runs on a pool of threads; a diverged run gives its error, the others go on.

    The kernel runs in a background thread while this one waits in steps of
    :data:`POLL_PERIOD`, so that a Ctrl-C (KeyboardInterrupt) is heard at once: the kernel's runs
    stop at their next check, a few milliseconds of work later, and the interrupt propagates.

    Args:
        specs: The runs, each resolved or prepared (:func:`prepare`, whose record is then not
            built again); each controller object must appear in one run only.
        threads: Worker threads; all cores by default.
        progress: Called with the completed fraction of all the runs' control periods, in
            [0, 1], every :data:`POLL_PERIOD` while they run.

    Raises:
        ConfigurationError: The kernel does not support one of the runs, or a controller is
            shared between runs.
        KeyboardInterrupt: Interrupted; no run's result is kept.
    """
    if _IMPORT_ERROR is not None:
        raise ConfigurationError(f"The native engine cannot run this simulation: {_IMPORT_ERROR}.")
    runs = [item.spec if isinstance(item, PreparedRun) else item for item in specs]
    require_own_controllers(runs)
    count = (os.cpu_count() or 1) if threads is None else threads
    check_scalar(count, "threads", integer=True, minimum=1, alternative="or None for all cores")
    results: list[SimulationResult | SimulationDivergedError] = []
    total = max(sum(spec.timing.steps for spec in runs), 1)
    done = 0
    for first in range(0, len(specs), BATCH):
        chunk = [
            item if isinstance(item, PreparedRun) else _prepared(item)
            for item in specs[first : first + BATCH]
        ]
        natives = [prepared.native for prepared in chunk]

        def report(periods: int, done: int = done) -> None:
            if progress is not None:
                progress(min(done + periods, total) / total)

        try:
            outputs = _interruptible_batch(natives, count, report)
        except (ValueError, RuntimeError, MemoryError) as e:  # the kernel's checks, or no memory
            raise ConfigurationError(
                f"The native engine refused the run specification: {e}. Run it with "
                f"{PYTHON_ENGINE} to see which value is wrong, and report the case."
            ) from e
        done += sum(prepared.spec.timing.steps for prepared in chunk)
        if progress is not None:
            progress(done / total)
        del natives
        while outputs:  # the C++ logs are freed as their copies are made
            prepared = chunk[len(results) - first]
            results.append(_finish(prepared.spec, outputs.pop(0), prepared.dynamics))
        del chunk
    return results


POLL_PERIOD = 0.05
"""Seconds between two looks of :func:`run_many` at a running batch (progress, Ctrl-C)."""


def _interruptible_batch(natives: list[Any], threads: int, report: Callable[[int], None]) -> list[Any]:
    """``_core.simulate_batch`` in a background thread; this thread reports and hears Ctrl-C.

    The end of the batch is an Event of our own, not ``Thread.join``: a join that a
    KeyboardInterrupt interrupts may mark a running thread stopped (CPython gh-90882), and a kernel
    thread still running at the interpreter's exit aborts it.
    """
    tracker = _core.BatchProgress()
    box: dict[str, Any] = {}
    finished = threading.Event()

    def work() -> None:
        try:
            box["outputs"] = _core.simulate_batch(natives, threads, tracker)
        except BaseException as e:  # noqa: BLE001 - re-raised in the calling thread
            box["error"] = e
        finally:
            finished.set()

    threading.Thread(target=work, name="nnsmc-kernel", daemon=True).start()
    try:
        while not finished.wait(POLL_PERIOD):
            report(tracker.periods)
    except BaseException:  # KeyboardInterrupt, or an exception raised by the progress callback
        tracker.cancel()  # every run stops at its next check, milliseconds away
        while True:
            try:
                finished.wait()
                break
            except KeyboardInterrupt:  # a second Ctrl-C: the kernel is stopping already
                continue
        raise
    if "error" in box:
        raise box["error"]
    return box["outputs"]


def require_own_controllers(specs: Sequence[SimulationSpec]) -> None:
    """Raise :class:`ConfigurationError` if two runs share a controller (it holds their state)."""
    if len({id(spec.controller) for spec in specs}) != len(specs):
        raise ConfigurationError(
            "Each run of a batch needs its own controller object (they hold the adapted state): "
            "build one per run, e.g. with make_controller."
        )


def _prepared(spec: SimulationSpec) -> PreparedRun:
    """:func:`prepare`, its refusal in the words of an engine asked for by name."""
    try:
        return prepare(spec)
    except KernelUnsupported as e:
        raise KernelUnsupported(
            f"The native engine cannot run this simulation: {e}. Use {PYTHON_ENGINE} (or "
            '"auto", which falls back to it).'
        ) from e


def _gains(names: list[str], table: Vector) -> dict[str, Vector]:
    """The logged gains by the names of ``controller.adapted_gains()``.

    The kernel's ``log_gains`` writes them in that order, as equal-width blocks of columns.
    """
    if not names:
        return {}
    width = table.shape[1] // len(names)
    return {name: table[:, i * width : (i + 1) * width].copy() for i, name in enumerate(names)}


def _restore(controller: Controller, state: Any) -> None:
    """Give the controller object its final adapted state, as after a Python run."""
    if state is None:  # a law that does not adapt
        return
    restore = getattr(type(controller), "restore_state", None)
    record = None if restore is None else get_type_hints(restore).get("state")
    if restore is None or record is None:
        raise KernelUnsupported(
            f"controller {type(controller).__name__} adapts in the kernel but has no "
            "restore_state(self, state: <its state record>) to take its final state"
        )
    restore(controller, from_kernel(state, record))


def _finish(
    spec: SimulationSpec, output: Any, dynamics: str
) -> SimulationResult | SimulationDivergedError:
    initial = {name: np.array(value) for name, value in spec.controller.adapted_gains().items()}
    rows = int(output.rows)
    log = RunLog(
        np.array(output.q),
        np.array(output.v),
        np.array(output.tau),
        np.array(output.tau_cmd),
        np.array(output.q_read) if spec.measurement is not None else None,
        np.array(output.v_read) if spec.measurement is not None else None,
        _gains(list(initial), np.asarray(output.gains)),
        initial_gains=initial,
    )
    _restore(spec.controller, output.final_state)
    plant = spec.plant
    plant.load_payload(float(output.payload_mass))  # the plant as a Python run leaves it
    if isinstance(plant, HydraulicPlant):
        hydraulics = output.hydraulics
        log.signals = {name: np.array(getattr(hydraulics, name)) for name in SIGNALS}
        plant.restore_state(from_kernel(output.hydraulic_state, HydraulicState))
        if output.status == _core.STEP_FAILED:
            f = output.failure
            raise plant.too_many_steps(f.h, f.norm, spec.timing.dt)
    integrator = spec.integrator
    if integrator is not None:
        integrator.stats = from_kernel(output.stats, IntegrationStats)
    period = spec.timing.every * spec.timing.dt
    if output.status == _core.CANCELLED:  # only an interrupted batch cancels its runs
        raise KeyboardInterrupt
    if output.status == _core.LEFT_LIMITS:
        error = log.divergence(rows - 1, rows, spec.limits, spec.plant, period)
        if error is None:  # the kernel and RunLog.divergence disagree on the limits
            raise RuntimeError(f"the kernel stopped at row {rows - 1}, which is within the limits")
        return error
    if output.status == _core.STEP_FAILED:
        f = output.failure
        where = (f.t, f.tried, f.h, f.norm, f.rejections, np.array(f.y), np.array(f.ratio))
        if isinstance(integrator, Rosenbrock2):
            return integrator.divergence_error(*where)
        assert isinstance(integrator, DormandPrince45)
        return integrator.divergence_error(*where, np.array(f.stages))
    return record_engine(assemble_result(spec, log), "native", *kernel_build(), dynamics=dynamics)
