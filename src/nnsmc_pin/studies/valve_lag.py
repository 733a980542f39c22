"""Why SMC's joint 2 lags in the bench's valve mode (issue 26 §3): the gravity feed-forward.

In valve mode the command sets a spool opening, hence a flow and a velocity: a joint is at rest
only when its command is near zero. SMC's command (eq. 14) carries the nominal gravity ``G^(q)``
as a feed-forward, which the robust term ``-K s`` has to cancel, so the arm settles where
``K s = G^``: ``s = e' + lambda e`` of about ``G^ / K``, an error ``e = G^ / (K lambda)`` whatever
the valve's gain. :func:`valve_gain_scan` scales the valves' flow gain (the rated flow, which scales
the flow per unit of command as a torque-to-opening gain would, where the spool does not saturate)
and :func:`gravity_share` measures the error against that prediction.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from nnsmc_pin.controllers.table2 import TABLE2_ROBUST_GAIN, TABLE2_SLOPE
from nnsmc_pin.metrics import tracking_metrics
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import execute, execute_many
from nnsmc_pin.studies.bench_modes import in_mode
from nnsmc_pin.studies.experiment import controller_run

GAIN_SCALES = (0.5, 1.0, 2.0)
"""Factors on the valves' flow gain."""


def with_flow_gain(scenario: Scenario, scale: float) -> Scenario:
    """``scenario`` with its valves' rated flow (their flow gain) times ``scale``."""
    hydraulics = scenario.hydraulics
    assert hydraulics is not None
    valve = dataclasses.replace(hydraulics.valve, rated_flow=hydraulics.valve.rated_flow * scale)
    return dataclasses.replace(scenario, hydraulics=dataclasses.replace(hydraulics, valve=valve))


def valve_bench() -> Scenario:
    """``paper-bench`` in valve mode (the paper's Section 5 hardware)."""
    return in_mode(load_scenario("paper-bench"), "valve")


def valve_gain_scan(
    scales: Sequence[float] = GAIN_SCALES, threads: int | None = None
) -> dict[float, np.ndarray]:
    """SMC's RMSE after the payload per joint [rad] in valve mode, by flow-gain factor."""
    bench = valve_bench()
    specs = [controller_run(with_flow_gain(bench, s), "smc") for s in scales]
    window = bench.windows["after"] if bench.windows else (10.0, math.inf)
    return {
        s: np.full(3, np.nan) if isinstance(r, Exception) else tracking_metrics(r, *window).rmse
        for s, r in zip(scales, execute_many(specs, "native", threads), strict=True)
    }


class GravityShare(NamedTuple):
    """SMC's joint error against its gravity feed-forward, after the payload, per joint.

    Attributes:
        correlation: Correlation of the error ``e`` with ``G^(q)``.
        predicted: RMS of ``G^ / (K lambda)`` [rad], the error at which ``-K s`` cancels ``G^``.
        rmse: RMSE of ``e`` [rad].
        share: RMS of ``G^`` over RMS of the whole command ``tau*`` (which ``-K s`` mostly cancels).
    """

    correlation: np.ndarray
    predicted: np.ndarray
    rmse: np.ndarray
    share: np.ndarray


def gravity_share(result: SimulationResult | None = None) -> GravityShare:
    """:class:`GravityShare` of SMC on the valve-mode bench (``result``: that run, else run here)."""
    bench = valve_bench()
    result = result or execute(controller_run(bench, "smc"), "native")
    nominal = bench.nominal_robot(load_robot(bench.robot))
    after = result.t >= (bench.windows["after"][0] if bench.windows else 10.0)
    gravity = np.array([nominal.gravity(q) for q in result.q[after]])
    error = result.q[after] - result.q_ref[after]
    # NaN on a joint without gravity (joint 1's vertical axis).
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = np.array([np.corrcoef(error[:, j], gravity[:, j])[0, 1] for j in range(3)])
    predicted = gravity / (np.array(TABLE2_ROBUST_GAIN) * np.array(TABLE2_SLOPE))
    rms = lambda x: np.sqrt(np.mean(x**2, axis=0))  # noqa: E731
    return GravityShare(
        correlation, rms(predicted), rms(error), rms(gravity) / rms(result.tau_cmd[after])
    )


def main() -> None:
    """Print the scan and the feed-forward's share."""
    for scale, rmse in valve_gain_scan().items():
        print(
            f"valve mode, SMC, flow gain x{scale:g}: RMSE after the payload [deg] "
            + " / ".join(f"{math.degrees(v):.3f}" for v in rmse)
        )
    share = gravity_share()
    print("SMC's error against its gravity feed-forward G^(q), after the payload, joints 1-3:")
    print("  correlation of e with G^: " + " / ".join(f"{v:.3f}" for v in share.correlation))
    print(
        "  RMS of G^ / (K lambda) [deg]: "
        + " / ".join(f"{math.degrees(v):.3f}" for v in share.predicted)
    )
    print("  RMSE of e [deg]: " + " / ".join(f"{math.degrees(v):.3f}" for v in share.rmse))
    print("  RMS of G^ / RMS of the command: " + " / ".join(f"{v:.2f}" for v in share.share))


if __name__ == "__main__":
    main()
