"""The native engine: a :class:`SimulationSpec` executed by the compiled kernel ``nnsmc_pin._core``.

The kernel (C++17 on the Pinocchio of the ``pin`` wheel, bound with nanobind; sources in
``src/cpp/nnsmc/``, a header per concept named as its Python twin) runs a whole closed loop with
the GIL released: reference, plant (``aba`` of the true model per payload level, friction),
controller, integrator, measurement model, divergence detection and logging into preallocated
arrays. It is an implementation of the Python loop (:func:`~.python_engine.run_python`), which stays
the specification: ``tests/test_native.py`` holds the two equal to 1e-9 for every registered
controller and both modes.

What crosses the boundary is declared once per part: each built-in part returns its kernel record
from its own ``kernel_spec()`` (:mod:`nnsmc_pin.boundary`), :func:`kernel_run` gathers them into
a :class:`RunSpec` record, and the copier moves it into the kernel's structs by name. So the
engine choice follows from what a run contains: a part without a kernel twin (a user's class, a
subclass of a built-in) or a field the kernel does not declare makes :func:`unsupported` give the
reason, ``auto`` run the Python loop and ``native`` refuse. The adapted states come back as named
structs (``controllers/registry.hpp``'s ``ControllerState``) into the controller's ``restore_state``.

Models cross into C++ as the text of ``pin.Model.saveToString()``, parsed once per
:class:`~nnsmc_pin.model.robot.RobotModel` and choice of dynamics and cached beside it; a batch
shares them read-only between threads, each run with its own ``pinocchio::Data`` or generated
workspace. A run's rigid-body terms are Pinocchio's generic algorithms or their generated code
(:mod:`~nnsmc_pin.simulation.generated_dynamics`), as :func:`run_dynamics` decides.
"""

from __future__ import annotations

import os
import threading
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any, get_type_hints

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from packaging.version import Version

from nnsmc_pin.boundary import from_kernel, kernel_spec_of, to_kernel
from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.exceptions import (
    ConfigurationError,
    GeneratedDynamicsError,
    KernelUnsupported,
    ModelLoadError,
    SimulationDivergedError,
)
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.plant.dormand_prince import DormandPrince45, DormandPrinceSpec
from nnsmc_pin.plant.hydraulics.plant import SIGNALS, HydraulicPlant, HydraulicSpec, HydraulicState
from nnsmc_pin.plant.integrators import IntegrationStats, RK4Spec
from nnsmc_pin.plant.measurement import MeasurementSpec
from nnsmc_pin.plant.plant import PlantSpec
from nnsmc_pin.plant.rosenbrock import Rosenbrock2, Rosenbrock2Spec
from nnsmc_pin.simulation import generated_dynamics
from nnsmc_pin.simulation.resolved_run import SimulationSpec
from nnsmc_pin.simulation.result import SimulationResult, record_engine
from nnsmc_pin.simulation.run_log import RunLog, assemble_result
from nnsmc_pin.user_warnings import warn_user
from nnsmc_pin.validation import check_scalar

_IMPORT_ERROR: str | None = None
try:
    from nnsmc_pin import _core  # type: ignore[attr-defined]
except ImportError as e:  # pragma: no cover - a broken build
    _core = None
    _IMPORT_ERROR = f"the compiled kernel nnsmc_pin._core does not import ({e})"
else:
    if Version(_core.pinocchio_version()) != Version(pin.__version__):  # pragma: no cover
        _IMPORT_ERROR = (
            f"the kernel was built against Pinocchio {_core.pinocchio_version()} but pin "
            f"{pin.__version__} is installed; reinstall nnsmc-pin (pip install --force-reinstall .)"
        )
        _core = None
_WARNED = False
_WARNED_DYNAMICS = False

BATCH = 32
"""Runs per kernel call in :func:`run_many`: bounds the memory of the logs in flight."""

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class ControllerSpec:
    """The kernel record of the controller (``controllers.hpp``).

    The nominal model and the record of the law, one of the closed set ``ControllerLaw``.
    """

    nominal: RobotModel
    law: Any


@dataclass(frozen=True)
class ContinuousDrive:
    """The continuous mode's drive (``simulator.hpp``): the law inside the integrator."""

    integrator: DormandPrinceSpec | RK4Spec | Rosenbrock2Spec


@dataclass(frozen=True)
class SampledTorqueDrive:
    """The sampled mode on torque sources (``simulator.hpp``): RK4 steps per control period."""

    substeps: int


@dataclass(frozen=True)
class HydraulicDrive:
    """The sampled mode on the hydraulic bench (``simulator.hpp``), its fixed RK4 substeps or 1."""

    bench: HydraulicSpec
    substeps: int


class RigidBodyTerms(Enum):
    """The closed set of a run's rigid-body terms, named as the kernel's ``RigidBodyTerms``.

    Each member's value is its name in :func:`simulate`'s ``dynamics``: Pinocchio's algorithms
    generated for the model, or its generic algorithms.
    """

    GENERATED = "generated"
    PINOCCHIO = "pinocchio"


@dataclass(frozen=True)
class RunSpec:
    """The kernel record of one run (``simulator.hpp``): every part's record, and the timing.

    ``drive`` is one of the closed set of drives; ``dynamics`` the rigid-body terms every model of
    the run evaluates by (the kernel checks that its models do).
    """

    plant: PlantSpec
    controller: ControllerSpec
    reference: Any
    q0: Vector
    v0: Vector
    drive: ContinuousDrive | SampledTorqueDrive | HydraulicDrive
    dt: float
    steps: int
    every: int
    measurement: MeasurementSpec | None
    position_limit: float
    velocity_limit: float
    torque_limit: float
    adapt: bool
    dynamics: RigidBodyTerms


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


_MODELS: weakref.WeakKeyDictionary[RobotModel, dict[str, Any]] = weakref.WeakKeyDictionary()


def available() -> bool:
    """Whether the compiled kernel imports and matches the installed Pinocchio."""
    return _IMPORT_ERROR is None


def kernel_build() -> tuple[str, str]:
    """The Pinocchio version and the compiler the kernel was built with."""
    return _core.pinocchio_version(), _core.compiler()


def warn_unavailable() -> None:
    """Warn once that ``engine="auto"`` falls back to Python because the kernel is missing."""
    global _WARNED
    if _IMPORT_ERROR is not None and not _WARNED:
        _WARNED = True
        warn_user(
            f"nnsmc-pin runs on the Python engine, about 25x slower: {_IMPORT_ERROR}. Reinstall "
            "with a C++ compiler present (pip install .)."
        )


def unsupported(spec: SimulationSpec) -> str | None:
    """Why the kernel cannot run ``spec``, or None when it can.

    Decided from what the run contains: every part must have a kernel twin declared by its own
    class, and every record field a struct field of the same name (:mod:`nnsmc_pin.boundary`).
    This builds the run's record to find out; an engine choice uses :func:`prepare` instead, which
    keeps it for the run.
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
    return PreparedRun(spec, dynamics, to_kernel(record, _core, _ModelParser(dynamics)))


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
                "engine='python' to see which value is wrong, and report the case."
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


def run_dynamics(spec: SimulationSpec) -> str:
    """``"generated"`` or ``"pinocchio"``: the rigid-body terms the kernel evaluates for ``spec``.

    Its ``dynamics``, or by default generated where the plant's and the controller's models build,
    else Pinocchio's algorithms with one warning.

    Raises:
        GeneratedDynamicsError: ``dynamics="generated"`` and a model's library does not build.
    """
    if spec.dynamics == "pinocchio":
        return "pinocchio"
    try:
        for robot in (spec.plant.robot, spec.controller.robot):
            native_model(robot, "generated")
    except GeneratedDynamicsError as e:
        if spec.dynamics == "generated":
            raise
        global _WARNED_DYNAMICS
        if not _WARNED_DYNAMICS:
            _WARNED_DYNAMICS = True
            warn_user(f"{e} The native engine calls Pinocchio's algorithms instead.")
        return "pinocchio"
    return "generated"


def native_model(robot: RobotModel, dynamics: str = "pinocchio") -> Any:
    """The kernel's read-only copy of ``robot.model``, parsed once per :class:`RobotModel`.

    With ``dynamics="generated"`` it evaluates by the model's generated library.

    Raises:
        ModelLoadError: The kernel cannot read the model.
        GeneratedDynamicsError: ``dynamics="generated"`` and the library does not build or load.
    """
    models = _MODELS.setdefault(robot, {})
    model = models.get(dynamics)
    if model is None:
        try:
            model = _core.Model(robot.model.saveToString())
        except (ValueError, RuntimeError) as e:
            raise ModelLoadError(
                f"The native engine could not read the model of {robot.name!r} ({e}); use "
                "engine='python' for it."
            ) from e
        if dynamics == "generated":
            generated_dynamics.load(model, robot.model)
        models[dynamics] = model
    return model


def floor(plant: RobotModel, nominal: RobotModel, evaluations: int, dynamics: str = "pinocchio") -> None:
    """Two ``rnea`` and one ``aba`` per evaluation, nothing else: the kernel's lower bound.

    Args:
        plant: Model of the forward dynamics.
        nominal: Model of the two inverse-dynamics calls.
        evaluations: Right-hand-side evaluations to reproduce, >= 0.
        dynamics: ``"pinocchio"`` (its generic algorithms) or ``"generated"`` (their generated
            code), as a run evaluates them.

    Raises:
        ConfigurationError: ``evaluations`` is not an integer >= 0, or the models differ in size.
        GeneratedDynamicsError: ``dynamics="generated"`` and a library does not build.
    """
    check_scalar(evaluations, "evaluations", integer=True, minimum=0)
    if plant.nv != nominal.nv:
        raise ConfigurationError(
            f"The floor needs two models of one size, got {plant.nv} and {nominal.nv} joints."
        )
    rng = np.random.default_rng(0)
    q, v, tau = (rng.uniform(-1.0, 1.0, plant.nv) for _ in range(3))
    _core.pinocchio_floor(
        native_model(plant, dynamics), native_model(nominal, dynamics), q, v, tau, int(evaluations)
    )


def kernel_run(spec: SimulationSpec) -> RunSpec:
    """The kernel record of ``spec``: each part's own record, the drive, the timing and the dynamics.

    In the sampled mode the plant is started here, as :func:`~.python_engine.run_python` starts it,
    so the kernel gets the start state and the substeps the Python side computes (the one rule).
    The dynamics (:func:`run_dynamics`) are decided last, once every part has its record.

    Raises:
        KernelUnsupported: A part without a kernel twin (:func:`~nnsmc_pin.boundary.kernel_spec_of`).
        GeneratedDynamicsError: ``dynamics="generated"`` and a model's library does not build.
    """
    timing, plant, controller = spec.timing, spec.plant, spec.controller
    plant_spec = kernel_spec_of(plant, "the plant's", timing.dt, timing.steps)
    drive: ContinuousDrive | SampledTorqueDrive | HydraulicDrive
    if timing.mode == "sampled":
        plant.load_payload(float(plant_spec.changes.masses[0]))
        plant.start(spec.q0, spec.v0)
        substeps = plant.substeps_for(timing.dt, timing.substeps)
        if isinstance(plant, HydraulicPlant):
            drive = HydraulicDrive(bench=plant.kernel_bench(), substeps=substeps)
        else:
            drive = SampledTorqueDrive(substeps=substeps)
    else:  # the drives are a closed set: no kernel run holds the bench and an integrator
        if isinstance(plant, HydraulicPlant) or spec.integrator is None:
            raise KernelUnsupported("a continuous run needs an integrator and torque sources")
        drive = ContinuousDrive(integrator=kernel_spec_of(spec.integrator, "integrator"))
    law = kernel_spec_of(controller, "controller", builtin="a built-in controller")
    reference = kernel_spec_of(spec.reference, "reference", builtin="built in")
    measurement = (
        None
        if spec.measurement is None
        else kernel_spec_of(spec.measurement, "measurement model", timing.dt, timing.steps, plant.nv)
    )
    return RunSpec(
        plant=plant_spec,
        controller=ControllerSpec(nominal=controller.robot, law=law),
        reference=reference,
        q0=spec.q0,
        v0=spec.v0,
        drive=drive,
        dt=timing.dt,
        steps=timing.steps,
        every=timing.every,
        measurement=measurement,
        position_limit=spec.limits.position,
        velocity_limit=spec.limits.velocity,
        torque_limit=spec.limits.torque,
        adapt=spec.adapt,
        dynamics=RigidBodyTerms(run_dynamics(spec)),
    )


def native_reference(reference: object) -> Any:
    """The kernel's struct of a built-in reference, with the Python side's floats.

    Raises:
        ConfigurationError: ``reference`` has no kernel twin.
    """
    try:
        return to_kernel(kernel_spec_of(reference, "reference", builtin="built in"), _core)
    except KernelUnsupported as e:
        raise ConfigurationError(
            f"The native engine cannot sample a {type(reference).__name__}: {e}."
        ) from e


def _prepared(spec: SimulationSpec) -> PreparedRun:
    """:func:`prepare`, its refusal in the words of an engine asked for by name."""
    try:
        return prepare(spec)
    except KernelUnsupported as e:
        raise KernelUnsupported(
            f"The native engine cannot run this simulation: {e}. Use engine='python' (or 'auto', "
            "which falls back to it)."
        ) from e


class _ModelParser:
    """The kernel's form of a record's non-record values: a model parsed once per dynamics."""

    def __init__(self, dynamics: str):
        self.dynamics = dynamics

    def __call__(self, value: object) -> Any:
        if isinstance(value, RobotModel):
            return native_model(value, self.dynamics)
        raise KernelUnsupported(f"the kernel cannot take a {type(value).__name__}")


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
