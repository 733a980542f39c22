"""Run a scenario with one or several controllers: the paper's comparison."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from nnsmc_pin.controllers.registry import CONTROLLERS, make_controller
from nnsmc_pin.model.robot import RobotModel, load_robot
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.scenario import Scenario
from nnsmc_pin.simulation.simulator import build_plant, simulate

PAPER_COMPARISON: tuple[str, ...] = tuple(CONTROLLERS)
"""The controllers of the paper's comparison, plus PD with gravity compensation."""

Progress = Callable[[str, float], None]
"""Called with ``(controller name, fraction of its run done)``."""


def run_controller(
    scenario: Scenario,
    name: str,
    robot: RobotModel | None = None,
    progress: Progress | None = None,
    duration: float | None = None,
) -> SimulationResult:
    """Simulate one controller on a scenario.

    The controller's nominal model is the scenario's robot without payload or friction; its gains
    are the constructor's defaults (Table 2) updated by the scenario's ``[controllers.NAME]`` table.

    Args:
        scenario: The experiment.
        name: Controller name, e.g. ``"nnsmc"``.
        robot: Nominal robot; loaded from ``scenario.robot`` by default.
        progress: Progress callback.
        duration: Simulated time [s]; the scenario's by default.
    """
    robot = robot or load_robot(scenario.robot)
    controller = make_controller(name, robot, scenario.dt, **scenario.controllers.get(name, {}))
    plant = build_plant(scenario, robot)
    report = None if progress is None else (lambda fraction: progress(name, fraction))
    return simulate(scenario, controller, plant=plant, progress=report, duration=duration)


def run_comparison(
    scenario: Scenario,
    names: Sequence[str] = PAPER_COMPARISON,
    progress: Progress | None = None,
    duration: float | None = None,
) -> dict[str, SimulationResult]:
    """Simulate several controllers on the same scenario; results by controller name."""
    robot = load_robot(scenario.robot)
    return {name: run_controller(scenario, name, robot, progress, duration) for name in names}
