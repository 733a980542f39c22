"""What the encoders contribute to NNSMC's limit cycle on the bench (issue 26 §3).

``paper-bench`` reads 5000-pulse encoders (20000 counts per revolution, x4 quadrature) and
differentiates them for the velocity. :data:`SENSING` runs the same bench three ways: with those
encoders, with exact positions (:data:`EXACT_COUNTS`, the same backward-difference velocity), and
with the true state (``q`` and ``q'`` read exactly). :func:`sensing_case` gives, for one way, NNSMC's
sustained oscillation per joint, NNSMC's and SMC's RMSE after the payload and SMC's stability limit
of K on joint 3 (:func:`~.stability_limit.stability_limit`, the valves x0.5, x1 and x2).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.metrics import tracking_metrics
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.simulator import execute_many
from nnsmc_pin.studies.experiment import controller_run
from nnsmc_pin.studies.oscillation import LimitCycle, run_oscillation, sustained
from nnsmc_pin.studies.stability_limit import StabilityLimit, stability_limit

Array = NDArray[np.float64]

EXACT_COUNTS = 2.0**40
"""Counts per revolution of "exact positions": 5.7e-12 rad, 5e7 times finer than the bench's
encoders (a ``[measurement]`` table takes no ``None``; no quantization at the bench's scale)."""

SENSING = ("encoders", "exact positions", "true state")
"""The ways the controller reads the bench: the scenario's encoders, unquantized, the true state."""


def with_sensing(scenario: Scenario, sensing: str) -> Scenario:
    """``scenario`` read through ``sensing`` (one of :data:`SENSING`); nothing else changes."""
    if sensing == "encoders":
        return scenario
    if sensing == "exact positions":
        table = {**(scenario.measurement or {}), "counts_per_rev": EXACT_COUNTS}
        return dataclasses.replace(scenario, measurement=table)
    if sensing == "true state":
        return dataclasses.replace(scenario, measurement=None)
    raise ValueError(f"sensing must be one of {SENSING}, got {sensing!r}")


class SensingCase(NamedTuple):
    """The bench read one way.

    Attributes:
        sensing: One of :data:`SENSING`.
        cycles: NNSMC's sustained oscillation per joint (onset NaN: none).
        nnsmc: NNSMC's RMSE after the payload (10-20 s) per joint [rad].
        smc: SMC's (Table 2) RMSE after the payload per joint [rad].
        limits: SMC's stability limit of K on joint 3 by valve scale.
    """

    sensing: str
    cycles: list[LimitCycle]
    nnsmc: Array
    smc: Array
    limits: dict[float, StabilityLimit]


def sensing_case(
    sensing: str, valve_scales: tuple[float, ...] = (0.5, 1.0, 2.0), threads: int | None = None
) -> SensingCase:
    """NNSMC's cycle, both laws' RMSE and SMC's K limit (joint 3) on the bench read ``sensing``."""
    scenario = with_sensing(load_scenario("paper-bench"), sensing)
    nnsmc, smc = execute_many(
        [controller_run(scenario, "nnsmc"), controller_run(scenario, "smc")], "native", threads
    )
    window = scenario.windows["after"] if scenario.windows else (10.0, math.inf)
    nan = np.full(3, np.nan)
    cycles = (
        [LimitCycle(math.nan, math.nan, (math.nan, math.nan), math.nan)] * 3
        if isinstance(nnsmc, Exception)
        else sustained(run_oscillation(nnsmc, scenario))
    )
    rmse = [nan if isinstance(r, Exception) else tracking_metrics(r, *window).rmse for r in (nnsmc, smc)]
    limits = {
        scale: stability_limit(2, scale, scenario=scenario, threads=threads) for scale in valve_scales
    }
    return SensingCase(sensing, cycles, rmse[0], rmse[1], limits)


def main() -> None:
    """Print the three cases."""
    for sensing in SENSING:
        case = sensing_case(sensing)
        onsets = " / ".join(
            "none" if math.isnan(c.onset) else f"{c.onset:.2f} s ({c.frequency:.1f} Hz)"
            for c in case.cycles
        )
        print(f"{sensing}: NNSMC's sustained oscillation j1 / j2 / j3: {onsets}")
        for name, rmse in (("NNSMC", case.nnsmc), ("SMC", case.smc)):
            print(
                f"  {name} RMSE after the payload [deg]: "
                + " / ".join(f"{math.degrees(v):.3f}" for v in rmse)
            )
        for scale, limit in case.limits.items():
            print(
                f"  SMC's K limit, joint 3, valves x{scale:g}: ({limit.stable:.1f}, "
                f"{limit.unstable:.1f}], cycle at {limit.onset_frequency:.1f} Hz"
            )


if __name__ == "__main__":
    main()
