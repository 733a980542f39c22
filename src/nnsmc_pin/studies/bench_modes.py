"""The bench's comparison in its three inner-loop modes (issue 17 §3): the results page's table.

``python -m nnsmc_pin.studies.bench_modes`` runs ``paper-bench`` (20 s, the 2 kg payload at 10 s, on
the kernel) with its inner loop as the paper's hardware (``valve``: the amplifier, no pressure
feedback), as a torque loop (``torque``) and as the static flow inverse (``direct``), and prints, per
mode, every controller's RMSE after the payload, NNSMC's spread over starts moved by ``k 1e-9`` rad
(``k = 1 .. 8``), and the shares of samples where the valves saturate and where the command exceeds
the actuators' capacity. The page ``docs/paper/hydraulic-bench.md`` quotes its output.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from nnsmc_pin.metrics import tracking_metrics
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.simulator import execute_many
from nnsmc_pin.studies.experiment import controller_run

LOOP_MODES = ("valve", "torque", "direct")
"""The inner loops, the paper's hardware first."""

CONTROLLERS = ("pd", "pdg", "smc", "nnsmc")
"""The controllers of the table."""


class ModeRow(NamedTuple):
    """One line of the table: a controller in a loop mode, after the payload (10-20 s).

    Attributes:
        mode: The inner loop.
        controller: The controller's registry name.
        rmse: RMSE per joint [rad], the unperturbed run.
        spread: ``(lowest, highest)`` RMSE per joint [rad] over the perturbed starts, or None.
        saturation: Share of samples with a saturated valve, per joint.
        over_capacity: Share of samples whose command exceeds the capacity, per joint.
    """

    mode: str
    controller: str
    rmse: np.ndarray
    spread: tuple[np.ndarray, np.ndarray] | None
    saturation: np.ndarray
    over_capacity: np.ndarray


def in_mode(scenario: Scenario, mode: str) -> Scenario:
    """``scenario`` with its bench's inner loop in ``mode``."""
    hydraulics = scenario.hydraulics
    assert hydraulics is not None
    loop = dataclasses.replace(hydraulics.inner_loop, mode=mode)
    return dataclasses.replace(scenario, hydraulics=dataclasses.replace(hydraulics, inner_loop=loop))


def bench_modes(
    modes: Sequence[str] = LOOP_MODES,
    controllers: Sequence[str] = CONTROLLERS,
    starts: int = 8,
    shift: float = 1e-9,
    threads: int | None = None,
) -> list[ModeRow]:
    """The table's rows, mode by mode; NNSMC's spread over ``starts`` starts moved by ``k shift``."""
    bench = load_scenario("paper-bench")
    rows = []
    for mode in modes:
        scenario = in_mode(bench, mode)
        specs = [controller_run(scenario, name) for name in controllers]
        moved = []
        if "nnsmc" in controllers:
            for k in range(1, starts + 1):
                spec = controller_run(scenario, "nnsmc")
                moved.append(dataclasses.replace(spec, q0=spec.q0 + k * shift))
        outcomes = execute_many(specs + moved, "native", threads)
        window = scenario.windows["after"] if scenario.windows else (10.0, math.inf)
        metrics = [
            None if isinstance(r, Exception) else tracking_metrics(r, *window) for r in outcomes
        ]
        spread_rmse = [m.rmse for m in metrics[len(specs) :] if m is not None]
        for name, m in zip(controllers, metrics[: len(specs)], strict=True):
            if m is None:
                nan = np.full(3, np.nan)
                rows.append(ModeRow(mode, name, nan, None, nan, nan))
                continue
            spread = None
            if name == "nnsmc" and spread_rmse:
                stacked = np.array(spread_rmse)
                spread = (stacked.min(axis=0), stacked.max(axis=0))
            rows.append(ModeRow(mode, name, m.rmse, spread, m.saturation, m.over_capacity))
    return rows


def markdown(rows: Sequence[ModeRow]) -> str:
    """The rows as the results page's markdown table [deg, %]."""
    lines = [
        "| loop | controller | j1 | j2 | j3 | NNSMC's spread j1 / j2 / j3 "
        "| valve saturated [%] | beyond capacity [%] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        rmse = [f"{math.degrees(v):.3f}" for v in row.rmse]
        spread = ""
        if row.spread is not None:
            spread = " / ".join(
                f"{math.degrees(lo):.3f}-{math.degrees(hi):.3f}"
                for lo, hi in zip(*row.spread, strict=True)
            )
        shares = [
            " / ".join(f"{100 * v:.1f}" for v in values)
            for values in (row.saturation, row.over_capacity)
        ]
        cells = [row.mode, row.controller, *rmse, spread, *shares]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    """Print the table."""
    print(markdown(bench_modes()))


if __name__ == "__main__":
    main()
