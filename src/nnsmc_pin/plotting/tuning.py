"""The figure of notebook 05: tracking error and adapted gains, redrawn for each knob setting.

The notebook binds ipywidgets sliders to :class:`~nnsmc_pin.studies.tuning.TuningKnobs` and
calls :meth:`TuningDashboard.update` on every change; each update is a full native run
(:func:`~nnsmc_pin.studies.tuning.tuning_run`), so the figure shows the closed loop itself.
"""

from __future__ import annotations

import io
import time

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.studies.tuning import TuningKnobs, tuning_run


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

    def png(self, dpi: int = 80) -> bytes:
        """The figure as PNG (for the notebook's Image widget)."""
        buffer = io.BytesIO()
        self.figure.savefig(buffer, format="png", dpi=dpi)
        return buffer.getvalue()

    def _step_time(self) -> float:
        step = self.scenario.payload.step_time
        return 0.0 if step is None else step
