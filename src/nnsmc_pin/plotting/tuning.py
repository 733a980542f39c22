"""Interactive NNSMC tuning: one knob setting -> one native paper-sim run -> the error and gain figure.

The notebook ``05_interactive_tuning`` binds ipywidgets sliders to :class:`TuningKnobs` and calls
:meth:`TuningDashboard.update` on every change. Each update is a full run of the scenario on the
compiled kernel (:func:`~nnsmc_pin.simulation.simulator.simulate` with ``engine="native"``), so
what the figure shows is the closed loop, not an approximation of it. The dashboard integrates with
ROS2 by default (0.4 s per 40 s run instead of Dormand-Prince's 1.0 s; its post-payload RMSEs differ
from Dormand-Prince's by at most 2e-3 relative on paper-sim, see the README's "Integrators");
``TuningDashboard(method="dp45")`` gives the default integrator's numbers.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from nnsmc_pin.controllers.adaptation import ENCODER_COUNT, default_learning_rates
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.simulation.plant import PayloadSchedule
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.rosenbrock import Rosenbrock2
from nnsmc_pin.simulation.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.simulator import build_plant, simulate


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
            if not (isinstance(value, (int, float)) and not isinstance(value, bool) and value >= 0.0):
                raise ConfigurationError(f"TuningKnobs.{name} must be a number >= 0, got {value!r}.")


def tuning_run(
    knobs: TuningKnobs, scenario: Scenario | None = None, method: str = "ros2"
) -> SimulationResult:
    """Run NNSMC with ``knobs`` on ``scenario`` (paper-sim by default) on the native engine.

    The payload keeps the scenario's switching times; its last level becomes ``payload_mass``.
    ``method`` names the continuous-mode integrator: ``"ros2"``, or ``"dp45"`` for the scenario's
    own ``[integrator]`` table.
    """
    scenario = scenario or load_scenario("paper-sim")
    payload = scenario.payload
    masses = payload.masses.copy()
    masses[-1] = knobs.payload_mass
    scenario = replace(scenario, payload=PayloadSchedule(payload.times, masses))
    robot = load_robot(scenario.robot)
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
        plant=build_plant(scenario, robot),
        integrator=integrator,
        engine="native",
    )


class TuningDashboard:
    """A figure of the tracking error and the adapted k1 and lambda_eqv, redrawn per knob setting.

    Attributes:
        figure: The figure, three rows: error [deg], k1 [N m s/rad], lambda_eqv [1/s].
        runs: Number of runs done.
        last_seconds: Wall time of the last run [s].
    """

    def __init__(self, scenario: Scenario | None = None, method: str = "ros2"):
        self.scenario = scenario or load_scenario("paper-sim")
        self.method = method
        self.figure: Figure = plt.figure(figsize=(8, 6.5), layout="constrained")
        self.axes = self.figure.subplots(3, 1, sharex=True)
        self.runs = 0
        self.last_seconds = float("nan")
        self.result: SimulationResult | None = None

    def update(self, knobs: TuningKnobs) -> SimulationResult:
        """Run the scenario with ``knobs`` and redraw the figure."""
        start = time.perf_counter()
        result = tuning_run(knobs, self.scenario, self.method)
        self.last_seconds = time.perf_counter() - start
        self.runs += 1
        self.result = result
        rows = (
            (np.degrees(result.error), "error [deg]"),
            (result.gains["k1"], "k1 [N m s/rad]"),
            (result.gains["lambda_eqv"], "lambda_eqv [1/s]"),
        )
        for ax, (values, label) in zip(self.axes, rows, strict=True):
            ax.clear()
            for joint in range(values.shape[1]):
                ax.plot(result.t, values[:, joint], label=f"joint {joint + 1}", linewidth=0.8)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        self.axes[0].legend(loc="upper left", fontsize="small", ncol=3)
        self.axes[-1].set_xlabel("time [s]")
        rmse = np.degrees(np.sqrt(np.mean(result.error[result.t >= self._step_time()] ** 2, axis=0)))
        self.axes[0].set_title(
            f"NNSMC on {self.scenario.name} ({self.method}): RMSE after the payload "
            f"{', '.join(f'{value:.3f}' for value in rmse)} deg (run {self.runs}, "
            f"{self.last_seconds:.2f} s)"
        )
        self.figure.canvas.draw_idle()
        return result

    def _step_time(self) -> float:
        step = self.scenario.payload.step_time
        return 0.0 if step is None else step
