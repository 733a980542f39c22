"""How long the bench's chambers spend below atmospheric pressure (issue 26 §3, the supply).

Below atmospheric pressure a real oil releases its dissolved air (and the free air expands), which
the model represents only through its fixed free-air fraction: there is no gas release or
re-absorption (:mod:`nnsmc_pin.plant.hydraulics.chamber`). :func:`below_atmosphere` measures how
much of a run that concerns: the share of samples in which a chamber of a joint is below 0 Pa gauge
(the tank's pressure), per joint, for each controller and inner-loop mode of ``paper-bench``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import execute_many
from nnsmc_pin.studies.bench_modes import CONTROLLERS, LOOP_MODES, in_mode
from nnsmc_pin.studies.experiment import controller_run


def share_below(result: SimulationResult, pressure: float = 0.0) -> np.ndarray:
    """Share of samples in which chamber a or b of each joint is below ``pressure`` [Pa gauge]."""
    low = np.minimum(result.signals["p_a"], result.signals["p_b"]) < pressure
    return np.mean(low, axis=0)


def below_atmosphere(
    modes: Sequence[str] = LOOP_MODES,
    controllers: Sequence[str] = CONTROLLERS,
    threads: int | None = None,
) -> dict[tuple[str, str], np.ndarray]:
    """:func:`share_below` of every ``(mode, controller)`` on the 20 s ``paper-bench`` run."""
    bench = load_scenario("paper-bench")
    keys = [(mode, name) for mode in modes for name in controllers]
    specs = [controller_run(in_mode(bench, mode), name) for mode, name in keys]
    outcomes = execute_many(specs, "native", threads)
    return {
        key: np.full(3, np.nan) if isinstance(r, Exception) else share_below(r)
        for key, r in zip(keys, outcomes, strict=True)
    }


def main() -> None:
    """Print the shares."""
    print("Share of the 20 s paper-bench run with a chamber below atmospheric pressure, j1 / j2 / j3:")
    for (mode, name), share in below_atmosphere().items():
        print(f"  {mode:6s} {name:6s} " + " / ".join(f"{100 * v:.1f} %" for v in share))


if __name__ == "__main__":
    main()
