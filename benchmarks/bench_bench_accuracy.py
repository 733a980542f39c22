"""The hydraulic bench's accuracy at its kinks (issue 26 §2) and its cost, measured in this process.

Run:  python benchmarks/bench_bench_accuracy.py [--duration 20] [--substeps 512] [--python-duration 1]

Figures:
1. Per inner-loop mode (valve, torque, sampled) and law (SMC, NNSMC): the largest ``|q - q_RK4|``
   [rad] over the run against RK4 at ``--substeps`` per 1 ms period (a quarter of that per
   0.2 ms sample of the 5 kHz sampled loop), with the change from half as many, with the kinks
   located and by the rule before issue 26 (no kink located, relative tolerance 1e-7), and the
   time ratio of the two (best of 3): the table of :mod:`nnsmc_pin.studies.bench_accuracy`.
2. The run's own sensitivity: how far a start moved by 1e-12 rad moves ``q`` (the kinks located).
3. SMC in valve mode, the rule's two parts apart: the kinks located or not, at 1e-7 and 1e-8.
4. The two engines on the same runs with the kinks located: the largest ``|q|`` difference [rad]
   over ``--python-duration`` s.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from nnsmc_pin.plant.kink_location import KINK_WINDOW
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.bench_accuracy import (
    LAWS,
    LOOPS,
    RULE_BEFORE,
    RULE_NOW,
    accuracy_scenario,
    accuracy_table,
    bench_run,
    converged_rk4,
    markdown,
)
from nnsmc_pin.studies.experiment import controller_run


def reference_substeps(loop: str, substeps: int) -> int:
    """RK4 steps per loop sample: the sampled loop's 0.2 ms samples take a quarter of the period's."""
    return substeps // 4 if loop == "sampled" else substeps


def table(duration: float, substeps: int, repeats: int) -> None:
    print(f"1. accuracy against RK4 over {duration:g} s")
    rows = []
    for loop in LOOPS:
        rows += accuracy_table(duration, reference_substeps(loop, substeps), repeats, loops=(loop,))
    print(markdown(rows, duration))


def sensitivity(duration: float) -> None:
    print(f"2. a start moved by 1e-12 rad moves q by, over {duration:g} s")
    for loop in LOOPS:
        scenario = accuracy_scenario(loop)
        for law in LAWS:
            runs = []
            for shift in (0.0, 1e-12):
                spec = controller_run(scenario, law, duration=duration)
                runs.append(execute(dataclasses.replace(spec, q0=spec.q0 + shift), "native").q)
            print(f"   {loop:>7s} {law:>5s}: {float(np.abs(runs[1] - runs[0]).max()):.1e} rad")


def rule_parts(duration: float, substeps: int) -> None:
    print(f"3. valve SMC over {duration:g} s against RK4 at {substeps}: the rule's parts")
    scenario = accuracy_scenario("valve")
    reference = converged_rk4(scenario, "smc", duration, substeps).q
    for name, rule in (
        ("before (no kink located, 1e-7)", RULE_BEFORE),
        ("no kink located, 1e-8", (1.0, RULE_NOW[1])),
        ("kinks located, 1e-7", (KINK_WINDOW, RULE_BEFORE[1])),
        ("kinks located, 3e-8", (KINK_WINDOW, 3e-8)),
        ("now (kinks located, 1e-8)", RULE_NOW),
    ):
        q, _ = bench_run(scenario, "smc", duration, rule=rule)
        print(f"   {name:>32s}: {float(np.abs(q - reference).max()):.1e} rad")


def engines(duration: float) -> None:
    print(f"4. native against Python, kinks located, largest |q| difference over {duration:g} s")
    for loop in LOOPS:
        scenario = accuracy_scenario(loop)
        for law in LAWS:
            native, _ = bench_run(scenario, law, duration)
            python, seconds = bench_run(scenario, law, duration, engine="python")
            print(
                f"   {loop:>7s} {law:>5s}: {float(np.abs(native - python).max()):.1e} rad "
                f"(Python {seconds:.0f} s)"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="[s] of the accuracy runs")
    parser.add_argument("--substeps", type=int, default=512, help="RK4 steps per 1 ms period")
    parser.add_argument("--python-duration", type=float, default=1.0, help="[s] of the engine runs")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per rule")
    args = parser.parse_args()
    table(args.duration, args.substeps, args.repeats)
    sensitivity(args.duration)
    rule_parts(args.duration, args.substeps)
    engines(args.python_duration)


if __name__ == "__main__":
    main()
