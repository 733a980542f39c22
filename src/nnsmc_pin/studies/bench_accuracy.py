"""The bench's integration accuracy across its kinks (issue 26 §2): the bench guide's accuracy table.

``python -m nnsmc_pin.studies.bench_accuracy [--duration S] [--substeps N [--per-period]]
[--repeats R]`` runs
``paper-bench`` (the 2 kg payload at 10 s) with SMC and NNSMC in three inner-loop modes, ``valve``
(the paper's hardware), ``torque`` (the default force loop) and ``sampled`` (the torque loop as a
digital controller at :data:`SAMPLED_RATE`), and prints, per mode and law, the largest
joint-position difference [rad] from converged RK4 of the error-controlled steps by the bench's
rule (:data:`RULE_NOW`: the kinks located, :mod:`nnsmc_pin.plant.hydraulics.kinks`, at its
tolerances) and by the rule before issue 26 (:data:`RULE_BEFORE`: the error control alone at its
tolerances), and the time ratio of the two in this process (``--repeats 0``: untimed).

"Converged RK4": fixed RK4 steps (``[hydraulics] substeps``) halved from :data:`FIRST_SUBSTEPS` per
period until ``q`` changes by less than :data:`CONVERGED` rad over the run (or ``--substeps N``
against ``N / 2``); the table gives the count and the last change. The runs read the true state
(no encoders: a count boundary turns a 1e-15 rad difference into a count's) and use Pinocchio's
calls (``dynamics = "pinocchio"``, the Python engine's arithmetic). The bench guide
(``docs/guides/hydraulic-bench.md``) quotes the output, and ``tests/test_bench_accuracy.py`` holds it.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from nnsmc_pin.plant.hydraulics import HydraulicPlant
from nnsmc_pin.plant.hydraulics.stepping import ATOL_BEFORE, STEP_ATOL, STEP_RTOL
from nnsmc_pin.plant.kink_location import KINK_WINDOW
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.bench_modes import in_mode
from nnsmc_pin.studies.experiment import controller_run

LOOPS = ("valve", "torque", "sampled")
"""The inner loops of the table."""

LAWS = ("smc", "nnsmc")
"""The controllers of the table."""

SAMPLED_RATE = 5000.0
"""[Hz] The sampled torque loop's rate (the bench guide's example), noise-free."""

FIRST_SUBSTEPS = 64
"""The RK4 steps per period the convergence starts from."""

CONVERGED = 1e-8
"""[rad] RK4 has converged when halving its step moves ``q`` by less."""

Rule = tuple[float, float, tuple[float, ...]]
"""A step rule, ``(kink_window, step_rtol, step_atol)`` of the bench's plant (:mod:`.stepping`)."""

RULE_NOW: Rule = (KINK_WINDOW, STEP_RTOL, STEP_ATOL)
"""The bench's step rule: the kinks located, its tolerances."""

RULE_BEFORE: Rule = (1.0, 1e-7, ATOL_BEFORE)
"""The rule before issue 26: no kink located, relative tolerance 1e-7, the absolute ones before."""

MOST_SUBSTEPS = 8192
"""The most RK4 steps per period tried; a reference that has not converged by then says so."""


class Reference(NamedTuple):
    """Converged RK4: its steps per period, its ``q`` (shape (N, n)) and its last change [rad]."""

    substeps: int
    q: np.ndarray
    change: float


class AccuracyRow(NamedTuple):
    """One line of the table.

    Attributes:
        loop: The inner loop (``valve``, ``torque``, ``sampled``).
        law: The controller's registry name.
        reference: Converged RK4.
        error: Largest ``|q - q_RK4|`` [rad] under :data:`RULE_NOW`.
        error_before: The same under :data:`RULE_BEFORE`.
        cost: Time of the run under :data:`RULE_NOW` over the time under :data:`RULE_BEFORE`.
    """

    loop: str
    law: str
    reference: Reference
    error: float
    error_before: float
    cost: float


def accuracy_scenario(loop: str) -> Scenario:
    """``paper-bench`` with its inner loop as ``loop``, the true state and Pinocchio's calls."""
    bench = load_scenario("paper-bench")
    scenario = in_mode(bench, "torque" if loop == "sampled" else loop)
    hydraulics = scenario.hydraulics
    assert hydraulics is not None
    if loop == "sampled":
        sampled = dataclasses.replace(hydraulics.inner_loop, rate=SAMPLED_RATE)
        hydraulics = dataclasses.replace(hydraulics, inner_loop=sampled)
    return dataclasses.replace(scenario, hydraulics=hydraulics, measurement=None, dynamics="pinocchio")


def bench_run(
    scenario: Scenario,
    law: str,
    duration: float,
    *,
    substeps: int | None = None,
    rule: Rule = RULE_NOW,
    engine: str = "native",
) -> tuple[np.ndarray, float]:
    """``q`` of one run, shape (N, n) [rad], and its wall time [s].

    ``substeps``: fixed RK4 steps per period (None: the error-controlled steps under ``rule``,
    the plant's ``(kink_window, step_rtol, step_atol)``).
    """
    hydraulics = scenario.hydraulics
    assert hydraulics is not None
    case = dataclasses.replace(scenario, hydraulics=dataclasses.replace(hydraulics, substeps=substeps))
    spec = controller_run(case, law, duration=duration)
    plant = spec.plant
    assert isinstance(plant, HydraulicPlant)  # the bench's scenario
    plant.kink_window, plant.step_rtol, plant.step_atol = rule
    start = time.perf_counter()
    result = execute(spec, engine)
    return result.q, time.perf_counter() - start


def converged_rk4(
    scenario: Scenario, law: str, duration: float, substeps: int | None = None
) -> Reference:
    """RK4 with its step halved until ``q`` moves by less than :data:`CONVERGED` rad.

    With ``substeps``, RK4 at that count, its change the one from half as many.
    """
    count = FIRST_SUBSTEPS if substeps is None else substeps // 2
    previous, _ = bench_run(scenario, law, duration, substeps=count)
    while True:
        count *= 2
        q, _ = bench_run(scenario, law, duration, substeps=count)
        change = float(np.abs(q - previous).max())
        if substeps is not None or change < CONVERGED or count >= MOST_SUBSTEPS:
            return Reference(count, q, change)
        previous = q


def accuracy_row(
    loop: str, law: str, duration: float, substeps: int | None = None, repeats: int = 3
) -> AccuracyRow:
    """The row of ``law`` in ``loop`` over ``duration`` [s], RK4 at ``substeps`` if given.

    The cost is the best of ``repeats`` timed runs of each rule (nan for 0 repeats: one run each,
    untimed).
    """
    scenario = accuracy_scenario(loop)
    reference = converged_rk4(scenario, law, duration, substeps)
    times: dict[Rule, float] = {}
    errors: dict[Rule, float] = {}
    for _ in range(max(repeats, 1)):
        for rule in (RULE_NOW, RULE_BEFORE):
            q, seconds = bench_run(scenario, law, duration, rule=rule)
            errors[rule] = float(np.abs(q - reference.q).max())
            times[rule] = min(times.get(rule, np.inf), seconds)
    cost = times[RULE_NOW] / times[RULE_BEFORE] if repeats else math.nan
    return AccuracyRow(loop, law, reference, errors[RULE_NOW], errors[RULE_BEFORE], cost)


def accuracy_table(
    duration: float,
    substeps: int | None = None,
    repeats: int = 3,
    loops: Sequence[str] = LOOPS,
    laws: Sequence[str] = LAWS,
    per_period: bool = False,
) -> list[AccuracyRow]:
    """The table's rows over ``duration`` [s] (:func:`accuracy_row`).

    ``substeps`` are RK4's steps per loop sample, or with ``per_period`` per 1 ms period
    (:func:`sample_substeps`).
    """
    return [
        accuracy_row(loop, law, duration, sample_substeps(loop, substeps, per_period), repeats)
        for loop in loops
        for law in laws
    ]


def sample_substeps(loop: str, substeps: int | None, per_period: bool) -> int | None:
    """RK4's steps per loop sample for ``substeps`` per 1 ms period (``per_period``), else as given.

    The sampled loop's five 0.2 ms samples a period take a quarter of the count each, a step 1.25
    times shorter than the other loops' (a power of 2, as the convergence halves it).
    """
    if substeps is None or not per_period or loop != "sampled":
        return substeps
    return substeps // 4


def markdown(rows: Sequence[AccuracyRow], duration: float) -> str:
    """The rows as the bench guide's markdown table; the time ratio column when timed."""
    timed = not any(math.isnan(row.cost) for row in rows)
    lines = [
        f"| loop | law | RK4 over {duration:g} s: steps per sample (change from half) "
        "| now [rad] | before issue 26 [rad] |" + (" time ratio |" if timed else ""),
        "|---|---|---|---|---|" + ("---|" if timed else ""),
    ]
    for row in rows:
        cells = [
            row.loop,
            row.law,
            f"{row.reference.substeps} ({row.reference.change:.1e})",
            f"{row.error:.1e}",
            f"{row.error_before:.1e}",
        ]
        if timed:
            cells.append(f"{row.cost:.2f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0, help="[s] of each run")
    parser.add_argument("--substeps", type=int, help="RK4 steps per period (default: converged)")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per rule (0: untimed)")
    parser.add_argument(
        "--per-period", action="store_true", help="--substeps per 1 ms period, not per loop sample"
    )
    args = parser.parse_args(argv)
    rows = accuracy_table(args.duration, args.substeps, args.repeats, per_period=args.per_period)
    print(markdown(rows, args.duration))


if __name__ == "__main__":
    main()
