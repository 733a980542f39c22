"""The closed loop on an identified model: each law with the identified, the true and a prior model.

Issue 27 §2. A controller's nominal model (eq. 2) is what it believes; here it is, in turn, the true
robot (``true``), the model identified from an excitation run (``identified``), and the
``[nominal] mass_scale`` prior 30 % light or heavy (``prior -30%``, ``prior +30%``: every body's
mass and rotational inertia times 0.7 or 1.3). Everything else of the scenario is unchanged: the
plant, its payload and friction, the gains. SMC, PD+G and ASMC use the nominal model as given
(ASMC adapts only its switching gain); NNSMC adapts its gains and Slotine-Li its inertial
parameters from the nominal start, so for them the model error is only where the adaptation
starts, and their RMSE need not grow with it. Each run's score is its whole-run RMSE per joint
[rad] (:func:`~nnsmc_pin.metrics.tracking.tracking_metrics`), printed in degrees.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError
from nnsmc_pin.metrics.tracking import tracking_metrics
from nnsmc_pin.model.nominal import NominalModel
from nnsmc_pin.model.robot import RobotModel, load_robot
from nnsmc_pin.scenario.scenario import Scenario
from nnsmc_pin.simulation.resolved_run import SimulationSpec, build_plant, resolve_run
from nnsmc_pin.simulation.simulator import execute_many
from nnsmc_pin.studies.experiment import controller_options

Vector = NDArray[np.float64]

FIXED_MODEL_LAWS = ("smc", "pdg", "asmc")
"""The laws that use their nominal model as given: they do not re-learn it."""

ADAPTIVE_LAWS = ("nnsmc", "slotine_li")
"""The laws that adapt from their nominal start: NNSMC its gains, Slotine-Li its inertias."""

PRIOR_SCALES = (0.7, 1.3)
"""The ``[nominal] mass_scale`` priors: every body's mass and inertia 30 % light and heavy."""

ADAPTED = {"nnsmc": "k1", "slotine_li": "mass", "asmc": "alpha"}
"""The adapted quantity each adaptive law's row reports, at the end of the run."""


def nominal_models(robot: RobotModel, identified: RobotModel) -> dict[str, RobotModel]:
    """The controllers' nominal models by label: true, identified and the two priors."""
    models = {"true": robot, "identified": identified}
    for scale in PRIOR_SCALES:
        models[f"prior {100 * (scale - 1):+.0f}%"] = NominalModel(np.asarray(scale)).of(robot)
    return models


@dataclass(frozen=True)
class LoopRun:
    """One law on one scenario with one nominal model.

    Attributes:
        scenario: The scenario's name.
        controller: The law's registry name.
        nominal: The nominal model's label (:func:`nominal_models`).
        rmse: Whole-run tracking RMSE per joint [rad]; NaN where the run diverged. Shape (nv,).
        adapted: The adapted quantity's final value (:data:`ADAPTED`), or None for a fixed law.
        diverged: The divergence message, or "".
    """

    scenario: str
    controller: str
    nominal: str
    rmse: Vector
    adapted: Vector | None
    diverged: str = ""


@dataclass(frozen=True)
class LoopComparison:
    """The rows of :func:`compare_nominals`, with the table that prints them."""

    runs: tuple[LoopRun, ...]

    def run(self, scenario: str, controller: str, nominal: str) -> LoopRun:
        """The row of ``controller`` on ``scenario`` with the ``nominal`` model."""
        for row in self.runs:
            if (row.scenario, row.controller, row.nominal) == (scenario, controller, nominal):
                return row
        raise KeyError((scenario, controller, nominal))

    def ratio(self, scenario: str, controller: str, nominal: str) -> Vector:
        """Per joint, the RMSE with ``nominal`` over the RMSE with the true model."""
        return self.run(scenario, controller, nominal).rmse / self.run(scenario, controller, "true").rmse

    def lines(self) -> list[str]:
        """The table: per scenario and law, the RMSE per joint [deg] and its ratio to the true model."""
        nominals = list(dict.fromkeys(row.nominal for row in self.runs))
        lines = [
            "| scenario | law | nominal | RMSE per joint [deg] | / true model | adapted, at the end |",
            "|---|---|---|---|---|---|",
        ]
        for scenario in dict.fromkeys(row.scenario for row in self.runs):
            for controller in dict.fromkeys(r.controller for r in self.runs if r.scenario == scenario):
                for nominal in nominals:
                    row = self.run(scenario, controller, nominal)
                    rmse = " / ".join(f"{math.degrees(x):.4f}" for x in row.rmse)
                    ratio = " / ".join(f"{x:.3f}" for x in self.ratio(scenario, controller, nominal))
                    adapted = (
                        ""
                        if row.adapted is None
                        else f"{ADAPTED[controller]} " + " / ".join(f"{x:.3g}" for x in row.adapted)
                    )
                    if row.diverged:
                        rmse, ratio, adapted = "diverged", "", row.diverged
                    lines.append(
                        f"| `{scenario}` | `{controller}` | {nominal} | {rmse} | {ratio} | {adapted} |"
                    )
        return lines


def loop_spec(scenario: Scenario, name: str, nominal: RobotModel, robot: RobotModel) -> SimulationSpec:
    """The run of law ``name`` on ``scenario`` believing ``nominal``; ``robot`` is the true robot.

    As :func:`~nnsmc_pin.studies.experiment.controller_run`, with the nominal model given instead of
    the scenario's ``[nominal]`` table; the scenario's gains.
    """
    if nominal.nv != robot.nv:
        raise ConfigurationError(
            f"The nominal model has {nominal.nv} joints and the robot {robot.nv}: identify the "
            f"scenario's robot {scenario.robot!r}."
        )
    controller = make_controller(name, nominal, scenario.dt, **controller_options(scenario, name))
    return resolve_run(scenario, controller, plant=build_plant(scenario, robot))


def compare_nominals(
    scenarios: Sequence[Scenario],
    identified: Mapping[str, RobotModel],
    controllers: Sequence[str] = FIXED_MODEL_LAWS + ADAPTIVE_LAWS,
    engine: str = "auto",
    progress: Callable[[float], None] | None = None,
) -> LoopComparison:
    """Run every law on every scenario with each nominal model of :func:`nominal_models`.

    Args:
        scenarios: The experiments, e.g. ``paper-exp`` and ``paper-bench``.
        identified: The identified model by scenario name (the robot identified on that plant).
        controllers: Registry names.
        engine: As :func:`~nnsmc_pin.simulation.simulator.simulate`.
        progress: Called with the completed fraction of all runs.

    Returns:
        One :class:`LoopRun` per scenario, law and nominal model; a diverged run is a row with its
        message, not an exception.
    """
    keys, specs = [], []
    for scenario in scenarios:
        if scenario.name not in identified:
            raise ConfigurationError(
                f"No identified model for scenario {scenario.name!r}; give one of {sorted(identified)}."
            )
        robot = load_robot(scenario.robot)
        for label, nominal in nominal_models(robot, identified[scenario.name]).items():
            for name in controllers:
                keys.append((scenario.name, name, label, robot.nv))
                specs.append(loop_spec(scenario, name, nominal, robot))
    runs = []
    outcomes = execute_many(specs, engine, None, progress)
    for (scenario_name, name, label, nv), outcome in zip(keys, outcomes, strict=True):
        if isinstance(outcome, SimulationDivergedError):
            nan = np.full(nv, math.nan)
            runs.append(LoopRun(scenario_name, name, label, nan, None, str(outcome)))
            continue
        key = ADAPTED.get(name)
        adapted = None if key is None else np.asarray(outcome.gains[key][-1], dtype=float)
        runs.append(LoopRun(scenario_name, name, label, tracking_metrics(outcome).rmse, adapted))
    return LoopComparison(tuple(runs))


__all__ = [
    "ADAPTED",
    "ADAPTIVE_LAWS",
    "FIXED_MODEL_LAWS",
    "PRIOR_SCALES",
    "LoopComparison",
    "LoopRun",
    "compare_nominals",
    "loop_spec",
    "nominal_models",
]
