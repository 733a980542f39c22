"""One setting of the NNSMC's tuning knobs -> one native run: what notebook 05's sliders drive.

:func:`tuning_run` builds NNSMC with the knobs' learning-rate scales and dead zones, sets the
scenario's payload, and runs it on the compiled kernel. It integrates with ROS2 by default (0.4 s
per 40 s paper-sim run instead of Dormand-Prince's 1.0 s; its post-payload RMSEs differ from
Dormand-Prince's by at most 2e-3 relative on paper-sim, see "Integrators" in docs/guides/engines.md);
``method="dp45"`` gives the scenario's own integrator. The figure is
:class:`nnsmc_pin.plotting.tuning.TuningDashboard`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from nnsmc_pin.controllers.adaptation import ENCODER_COUNT, default_learning_rates
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.plant.rosenbrock import Rosenbrock2
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.resolved_run import build_plant
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import simulate
from nnsmc_pin.validation import check_scalar


@dataclass(frozen=True)
class TuningKnobs:
    """What the sliders set.

    Attributes:
        slope_rate_scale: Factor on the default learning rates of lambda1 and lambda2 [-], >= 0.
        gain_rate_scale: Factor on the default learning rates of k1, k2 and k3 [-], >= 0.
        gain_dead_zone_counts: epsilon_s as an error of this many encoder counts, >= 0.
        slope_dead_zone_counts: epsilon_e as an error of this many encoder counts, >= 0.
        payload_mass: Mass of the payload step of the scenario [kg], >= 0.
    """

    slope_rate_scale: float = 1.0
    gain_rate_scale: float = 1.0
    gain_dead_zone_counts: float = 1.0
    slope_dead_zone_counts: float = 2.0
    payload_mass: float = 2.0

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            check_scalar(value, f"TuningKnobs.{name}", minimum=0.0, what="a number >= 0")


def tuning_run(
    knobs: TuningKnobs, scenario: Scenario | None = None, method: str = "ros2"
) -> SimulationResult:
    """Run NNSMC with ``knobs`` on ``scenario`` (paper-sim by default) on the native engine.

    The scenario's payload profile is scaled so that its largest mass is ``payload_mass``; the
    controller is built on the scenario's ``[nominal]`` model. A scenario without a payload keeps
    none.
    ``method`` names the continuous-mode integrator: ``"ros2"``, or ``"dp45"`` for the scenario's
    own ``[integrator]`` table.
    """
    scenario = scenario or load_scenario("paper-sim")
    payload, top = scenario.payload, float(scenario.payload.masses.max())
    if top > 0.0:
        payload = payload.scaled(knobs.payload_mass / top)
    scenario = replace(scenario, payload=payload)
    true_robot = load_robot(scenario.robot)
    robot = scenario.nominal_robot(true_robot)
    rates = default_learning_rates(scenario.dt, robot.nv)
    rates[0:2] *= knobs.slope_rate_scale
    rates[2:] *= knobs.gain_rate_scale
    controller = NeuralSlidingModeController(
        robot,
        scenario.dt,
        learning_rates=rates,
        gain_dead_zone=0.5 * (knobs.gain_dead_zone_counts * ENCODER_COUNT) ** 2,
        slope_dead_zone=0.5 * (knobs.slope_dead_zone_counts * ENCODER_COUNT) ** 2,
    )
    if method not in ("ros2", "dp45"):
        raise ConfigurationError(f"method must be 'ros2' or 'dp45', got {method!r}.")
    # ROS2 with its own tolerances; None: the scenario's own [integrator] (DP45 for paper-sim).
    integrator = Rosenbrock2() if method == "ros2" and scenario.mode == "continuous" else None
    return simulate(
        scenario,
        controller,
        plant=build_plant(scenario, true_robot),
        integrator=integrator,
        engine="native",
    )
