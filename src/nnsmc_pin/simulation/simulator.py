"""Running a controller on a scenario: the entry points, and the choice of engine.

:func:`simulate` resolves a scenario and its overrides into a :class:`~.resolved_run.SimulationSpec` and
:func:`execute` runs it on the engine :func:`plan` picks: the compiled kernel
(:mod:`.native`) when it implements every part of the run, else the Python loop
(:func:`~.python_engine.run_python`, the specification; its module describes the two modes and
the divergence checks). :func:`execute_many` runs a batch. The choice builds the kernel's record
of the run once and hands it to the run; ``engine="auto"`` says in one warning line when and why
it runs Python.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.exceptions import ConfigurationError, KernelUnsupported, SimulationDivergedError
from nnsmc_pin.plant.integrators import Integrator
from nnsmc_pin.plant.measurement import MeasurementModel
from nnsmc_pin.plant.plant import Plant
from nnsmc_pin.scenario.scenario import Scenario
from nnsmc_pin.simulation import native
from nnsmc_pin.simulation.hints import PINOCCHIO_DYNAMICS, PYTHON_ENGINE
from nnsmc_pin.simulation.python_engine import run_python
from nnsmc_pin.simulation.resolved_run import DivergenceLimits, SimulationSpec, resolve_run
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.user_warnings import warn_user

Vector = NDArray[np.float64]


ENGINES = ("auto", "native", "python")
"""Names of :func:`simulate`'s engines: the compiled kernel, the Python loop, or the first that fits."""


def simulate(
    scenario: Scenario,
    controller: Controller,
    *,
    plant: Plant | None = None,
    mode: str | None = None,
    dt: float | None = None,
    duration: float | None = None,
    substeps: int | None = None,
    integrator: Integrator | None = None,
    log_period: float | None = None,
    measurement: MeasurementModel | bool | None = None,
    freeze_adaptation: bool = False,
    reset: bool = True,
    q0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    limits: DivergenceLimits | None = None,
    progress: Callable[[float], None] | None = None,
    engine: str = "auto",
    dynamics: str | None = None,
) -> SimulationResult:
    """Run ``controller`` on the true plant of ``scenario``.

    Arguments left at None take the scenario's value.

    Args:
        scenario: Reference, payload, friction, duration and the default mode, control period
            and integrator.
        controller: The controller, built with ``dt`` equal to the run's control period. Its
            nominal model is its own business; the plant does not use it. After the run it holds
            its final adapted state, whichever engine ran it.
        plant: The true plant; by default :func:`build_plant` of the scenario's robot.
        mode: ``"sampled"`` or ``"continuous"``, see the module docstring.
        dt: Control period [s]: sampling, adaptation and (by default) logging period.
        duration: Simulated time [s], a whole multiple of ``dt``.
        substeps: RK4 steps per control period in sampled mode, >= 1, with torque sources (a
            hydraulic plant chooses its own and refuses any other than 1).
        integrator: Continuous-mode integrator, e.g. ``DormandPrince45(rtol=1e-8)`` or
            ``FixedStepRK4(5e-5)``; by default built from the scenario's ``[integrator]`` table.
            Its ``stats`` count the steps of this run afterwards.
        log_period: Spacing of the recorded samples [s], an integer multiple of ``dt``.
        measurement: Encoder model; None uses the scenario's ``[measurement]`` table if it has
            one, False forces the true state.
        freeze_adaptation: Skip ``controller.update``, so adapted weights keep their values.
        reset: Call ``controller.reset()`` before the run.
        q0: Initial joint positions [rad]; ``q_d(0)`` by default. Shape (nv,).
        v0: Initial joint velocities [rad/s]; ``qdot_d(0)`` by default. Shape (nv,).
        limits: Divergence bounds; :class:`DivergenceLimits` defaults when None.
        progress: Called with the completed fraction in [0, 1]: about every 1 % of the run on
            the Python engine, every 50 ms of wall time on the native engine.
        engine: ``"native"`` (the compiled kernel), ``"python"`` (the reference loop) or
            ``"auto"`` (native whenever it supports the controller and scenario, else Python).
        dynamics: The native engine's rigid-body terms: ``"generated"`` (Pinocchio's algorithms
            generated as C for the model, :mod:`~nnsmc_pin.simulation.generated_dynamics`) or
            ``"pinocchio"`` (its generic algorithms); None takes the scenario's ``dynamics``, by
            default generated where it builds. The Python engine always calls Pinocchio.

    Returns:
        The logged run, one row per ``log_period`` at the control instants.

    Raises:
        ConfigurationError: Bad mode, period, duration, integrator, engine, a controller built
            for another ``dt``, or ``engine="native"`` for a run the kernel does not support.
        SimulationDivergedError: A state or torque became non-finite or left ``limits``, or the
            adaptive integrator could not meet its tolerance above its minimum step.
    """
    if not isinstance(controller, Controller):
        name = controller if isinstance(controller, str) else type(controller).__name__
        raise ConfigurationError(
            f"simulate takes a controller object, got {name!r}: build it with "
            f"make_controller({name!r}, scenario.nominal_robot(), scenario.dt, ...) or run a "
            "registered controller on the scenario's gains with nnsmc_pin.studies.run_controller."
        )
    if reset:
        controller.reset()
    spec = resolve_run(
        scenario,
        controller,
        plant=plant,
        mode=mode,
        dt=dt,
        duration=duration,
        substeps=substeps,
        integrator=integrator,
        log_period=log_period,
        measurement=measurement,
        freeze_adaptation=freeze_adaptation,
        q0=q0,
        v0=v0,
        limits=limits,
        dynamics=dynamics,
    )
    return execute(spec, engine, progress)


def execute(
    spec: SimulationSpec, engine: str = "auto", progress: Callable[[float], None] | None = None
) -> SimulationResult:
    """Execute a resolved run on an engine, see :func:`simulate`.

    Raises:
        ConfigurationError: Unknown engine, or ``"native"`` for a run the kernel does not support.
        SimulationDivergedError: As :func:`simulate`.
    """
    choice = plan(spec, engine)
    if choice.prepared is None:
        return run_python(spec, progress)
    result = native.run_many([choice.prepared], threads=1, progress=progress)[0]
    if isinstance(result, SimulationDivergedError):
        raise result
    return result


def execute_many(
    specs: Sequence[SimulationSpec | EngineChoice],
    engine: str = "auto",
    threads: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> list[SimulationResult | SimulationDivergedError]:
    """Execute many resolved runs; a diverged run gives its error and the others go on.

    The runs the chosen engine puts on the kernel go through native batch calls on ``threads``
    threads (all cores by default), each in its own workspace, :data:`~.native.BATCH` runs at a
    time; the others run one by one on the Python engine. Either way each result is the one
    :func:`execute` gives for that run alone. ``progress`` is called with the completed fraction
    of all the runs' control periods. A run may come as the :class:`EngineChoice` that
    :func:`plan` made for it (``engine`` then does not apply to it), so that its record is not
    built again.

    Raises:
        ConfigurationError: As :func:`choose_engine`, or a controller shared between runs.
    """
    runs = [item.spec if isinstance(item, EngineChoice) else item for item in specs]
    native.require_own_controllers(runs)
    if engine not in ENGINES:
        raise ConfigurationError(f"engine must be one of {list(ENGINES)}, got {engine!r}.")
    outcomes: list[SimulationResult | SimulationDivergedError | None] = [None] * len(specs)
    steps = [spec.timing.steps for spec in runs]
    total = max(sum(steps), 1)

    def share(start: int, periods: int) -> Callable[[float], None] | None:
        if progress is None:
            return None
        return lambda fraction: progress((start + fraction * periods) / total)

    done = 0
    # The runs are planned a batch at a time, so that only one batch's kernel structs are held.
    for first in range(0, len(specs), native.BATCH):
        indices = range(first, min(first + native.BATCH, len(specs)))
        choices = {
            i: item if isinstance(item, EngineChoice) else plan(item, engine)
            for i, item in ((i, specs[i]) for i in indices)
        }
        prepared = {i: c.prepared for i, c in choices.items() if c.prepared is not None}
        periods = sum(steps[i] for i in prepared)
        if prepared:
            batch = native.run_many(list(prepared.values()), threads, share(done, periods))
            for index, outcome in zip(prepared, batch):
                outcomes[index] = outcome
        done += periods
        del prepared
        for index, choice in choices.items():
            if choice.engine == "python":
                try:
                    outcomes[index] = run_python(runs[index], share(done, steps[index]))
                except SimulationDivergedError as e:
                    outcomes[index] = e
                done += steps[index]
    if any(outcome is None for outcome in outcomes):  # every run was given an engine above
        raise RuntimeError("execute_many lost a run's outcome")
    return outcomes  # type: ignore[return-value]


@dataclass(frozen=True)
class EngineChoice:
    """The engine :func:`plan` chose for a run, with the kernel's record when it is the kernel.

    Attributes:
        spec: The run.
        engine: ``"native"`` or ``"python"``.
        prepared: The run's kernel struct, from its record built once (:func:`.native.prepare`),
            when the kernel runs it; None for the Python engine.
    """

    spec: SimulationSpec
    engine: str
    prepared: native.PreparedRun | None


_FALLBACKS: set[str] = set()
"""The reasons ``engine="auto"`` ran the Python engine for, each warned once."""


def plan(spec: SimulationSpec, engine: str) -> EngineChoice:
    """The engine that runs ``spec`` when ``engine`` is asked for, and the kernel's record for it.

    The record is built here once and handed to the run. ``"auto"`` runs the Python engine where
    the kernel does not support a part, and says so in one line, a :class:`RuntimeWarning` once per
    reason.

    Raises:
        ConfigurationError: Unknown engine, ``"native"`` for a run the kernel does not support
            (the message names what is unsupported), or ``dynamics="generated"`` for a run that
            the Python engine would run.
        GeneratedDynamicsError: ``dynamics="generated"`` and a model's library does not build.
    """
    if engine not in ENGINES:
        raise ConfigurationError(f"engine must be one of {list(ENGINES)}, got {engine!r}.")
    reason = 'the engine "python" was asked for'
    if engine != "python":
        try:
            return EngineChoice(spec, "native", native.prepare(spec))
        except KernelUnsupported as e:
            reason = str(e)
    if spec.dynamics == "generated":
        raise ConfigurationError(
            f'the dynamics "generated" run on the native engine only, and {reason}; use '
            f"{PINOCCHIO_DYNAMICS}: the Python engine calls Pinocchio's algorithms."
        )
    if engine == "native":
        raise ConfigurationError(
            f"The native engine cannot run this simulation: {reason}. Use {PYTHON_ENGINE} (or "
            '"auto", which falls back to it).'
        )
    if engine == "auto":
        if not native.available():
            native.warn_unavailable()
        elif reason not in _FALLBACKS:
            _FALLBACKS.add(reason)
            line = " ".join(reason.split())  # one line, whatever the reason's message holds
            warn_user(f"engine='auto' runs the Python engine: {line}.")
    return EngineChoice(spec, "python", None)


def choose_engine(spec: SimulationSpec, engine: str) -> str:
    """``"native"`` or ``"python"``: the engine that runs ``spec`` when ``engine`` is asked for.

    A query: the record it builds is not kept (:func:`plan` keeps it for the run).

    Raises:
        ConfigurationError: As :func:`plan`.
    """
    return plan(spec, engine).engine
