"""Identification shown on the paper's arm and on another robot (issue 27 §2): the whole study.

The Monte Carlo of each case (:mod:`.identification_monte_carlo`, its runs
:mod:`.identification_runs`): the paper's arm on torque sources (``paper-exp``), on the hydraulic
bench identified from its pressures (``paper-bench``), and the UR5 (``ur5-sim``); then the closed
loop on the models identified on the paper's arm (:mod:`.identified_loop`). :func:`run_study`
prints every table of ``docs/paper/identification.md``; ``benchmarks/bench_identification.py``
runs it.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel, load_robot
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.studies.identification_monte_carlo import (
    DEFAULT_ESTIMATOR,
    MonteCarloResult,
    monte_carlo,
)
from nnsmc_pin.studies.identification_runs import IdentificationCase
from nnsmc_pin.studies.identified_loop import LoopComparison, compare_nominals


def identified_robot(result: MonteCarloResult, estimator: str = DEFAULT_ESTIMATOR) -> RobotModel:
    """The robot with the inertias ``estimator`` identified from the first scored seed's run."""
    for outcome in result.outcomes:
        if estimator in outcome.scores:
            full = outcome.scores[estimator].estimate.full
            if full is None:
                break
            return full.apply(load_robot(load_scenario(result.case.scenario).robot))
    raise ConfigurationError(
        f"No seed of {result.case.scenario!r} has a {estimator!r} estimate with full parameters; "
        "see the Monte Carlo's failed seeds."
    )


CASES = (
    IdentificationCase("paper-exp"),
    IdentificationCase("paper-bench"),
    IdentificationCase("ur5-sim"),
)
"""The study's cases: the paper arm on torque sources and on the bench, and the UR5."""

LOOP_SCENARIOS = ("paper-exp", "paper-bench")
"""The scenarios of the closed-loop comparison, each with the model identified on its own plant."""


@dataclass(frozen=True)
class IdentificationStudy:
    """The whole study: the Monte Carlo of each case and the closed loop on the identified models."""

    monte_carlo: tuple[MonteCarloResult, ...]
    loop: LoopComparison | None

    def lines(self) -> list[str]:
        """Every table of the study, as the docs page shows them."""
        lines: list[str] = []
        for result in self.monte_carlo:
            lines += [*result.lines(), ""]
        if self.loop is not None:
            lines += self.loop.lines()
        return lines


def run_study(
    seeds: Sequence[int] = range(100),
    cases: Sequence[IdentificationCase] = CASES,
    loop_scenarios: Sequence[str] = LOOP_SCENARIOS,
    loop_duration: float | None = None,
    engine: str = "auto",
    echo: Callable[[str], None] = print,
) -> IdentificationStudy:
    """Run the Monte Carlo of every case, then the closed loop, printing progress and the tables.

    Args:
        seeds: The noise seeds of every case.
        cases: The Monte Carlo cases.
        loop_scenarios: Scenarios of the closed-loop comparison; each needs a case of its name,
            whose first seed's :data:`DEFAULT_ESTIMATOR` model it runs. Empty: no closed loop.
        loop_duration: The closed-loop runs' length [s]; the scenarios' when None.
        engine: As :func:`~nnsmc_pin.simulation.simulator.simulate`.
        echo: Where the lines go.
    """
    results = []
    for case in cases:
        start = time.perf_counter()
        marks: dict[str, int] = {}

        def progress(stage: str, fraction: float, case: IdentificationCase = case) -> None:
            tenth = int(10 * fraction)
            if tenth > marks.get(stage, -1):
                marks[stage] = tenth
                echo(f"  {case.scenario}: {stage} {10 * tenth} % ({time.perf_counter() - start:.0f} s)")

        result = monte_carlo(case, seeds, engine, progress=progress)
        echo(f"{case.scenario}: {len(seeds)} seeds in {time.perf_counter() - start:.1f} s")
        results.append(result)
        for line in result.lines():
            echo(line)
        echo("")
    loop = None
    if loop_scenarios:
        by_name = {result.case.scenario: result for result in results}
        missing = [name for name in loop_scenarios if name not in by_name]
        if missing:
            raise ConfigurationError(f"The closed loop needs a Monte Carlo case of {missing}.")
        scenarios = [load_scenario(name) for name in loop_scenarios]
        if loop_duration is not None:
            scenarios = [dataclasses.replace(s, duration=loop_duration, windows=None) for s in scenarios]
        identified = {name: identified_robot(by_name[name]) for name in loop_scenarios}
        start = time.perf_counter()
        loop = compare_nominals(scenarios, identified, engine=engine)
        echo(f"closed loop: {len(loop.runs)} runs in {time.perf_counter() - start:.1f} s")
        for line in loop.lines():
            echo(line)
    return IdentificationStudy(tuple(results), loop)
