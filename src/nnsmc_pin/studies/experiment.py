"""Run a scenario with one or several controllers: the paper's comparison."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

from nnsmc_pin.controllers.registry import PAPER_CONTROLLERS, make_controller
from nnsmc_pin.exceptions import SimulationDivergedError
from nnsmc_pin.model.robot import RobotModel, load_robot
from nnsmc_pin.scenario.gain_tables import constructor_options
from nnsmc_pin.scenario.scenario import Scenario
from nnsmc_pin.simulation.resolved_run import SimulationSpec, build_plant, resolve_run
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import execute, execute_many

Progress = Callable[[str, float], None]
"""Called with ``(controller name, fraction of its run done)``."""


def controller_options(scenario: Scenario, name: str) -> dict[str, Any]:
    """Constructor keywords of controller ``name`` from the scenario's ``[controllers.NAME]``.

    The table was checked when the scenario loaded; a ``box`` becomes the NNSMC's WeightBox.
    """
    return constructor_options(scenario.controllers.get(name, {}))


def controller_run(
    scenario: Scenario, name: str, robot: RobotModel | None = None, duration: float | None = None
) -> SimulationSpec:
    """The resolved run of controller ``name`` on ``scenario``, as :func:`run_controller` runs it.

    The controller's nominal model is the scenario's robot without the true payload or friction,
    with the scenario's ``[nominal]`` model error; its gains are the constructor's defaults
    (Table 2) updated by the scenario's ``[controllers.NAME]`` table. ``robot`` is the true robot.
    """
    robot = robot or load_robot(scenario.robot)  # the true robot
    nominal = scenario.nominal_robot(robot)
    controller = make_controller(name, nominal, scenario.dt, **controller_options(scenario, name))
    spec = resolve_run(scenario, controller, plant=build_plant(scenario, robot), duration=duration)
    return with_nominal(spec, scenario)


def with_nominal(spec: SimulationSpec, scenario: Scenario) -> SimulationSpec:
    """``spec`` with the scenario's ``[nominal]`` model error in its metadata.

    For a controller built on :meth:`Scenario.nominal_robot`, as :func:`controller_run` builds it.
    """
    return replace(spec, metadata={**spec.metadata, "nominal": scenario.nominal.metadata()})


def run_controller(
    scenario: Scenario,
    name: str,
    robot: RobotModel | None = None,
    progress: Progress | None = None,
    duration: float | None = None,
    engine: str = "auto",
) -> SimulationResult:
    """Simulate one controller on a scenario: :func:`controller_run` on an engine.

    Args:
        scenario: The experiment.
        name: Controller name, e.g. ``"nnsmc"``.
        robot: The true robot; loaded from ``scenario.robot`` by default.
        progress: Progress callback.
        duration: Simulated time [s]; the scenario's by default.
        engine: ``"auto"``, ``"native"`` or ``"python"``, see
            :func:`~nnsmc_pin.simulation.simulator.simulate`.
    """
    report = None if progress is None else (lambda fraction: progress(name, fraction))
    return execute(controller_run(scenario, name, robot, duration), engine, report)


def run_comparison(
    scenario: Scenario,
    names: Sequence[str] = PAPER_CONTROLLERS,
    duration: float | None = None,
    engine: str = "auto",
    threads: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> dict[str, SimulationResult]:
    """Simulate several controllers on the same scenario, as one batch; results by name.

    ``names`` defaults to :data:`~nnsmc_pin.controllers.registry.PAPER_CONTROLLERS`. The runs the
    kernel supports share one native batch call on ``threads`` threads (all cores by default).
    ``progress`` is called with the completed fraction of the whole batch.

    Raises:
        SimulationDivergedError: The first run that diverged, with its controller named.
    """
    robot = load_robot(scenario.robot)
    specs = [controller_run(scenario, name, robot, duration) for name in names]
    results = {}
    for name, outcome in zip(names, execute_many(specs, engine, threads, progress)):
        if isinstance(outcome, SimulationDivergedError):
            raise SimulationDivergedError(
                f"Controller {name!r}: {outcome}", outcome.time, outcome.joint, outcome.signal
            ) from outcome
        results[name] = outcome
    return results
