"""The hydraulic bench's accuracy at its kinks (issue 26 §2) and its cost, measured in this process.

Run:  python benchmarks/bench_bench_accuracy.py [--duration 20] [--substeps 512] [--python-duration 1]

Figures:
1. Per inner-loop mode (valve, torque, sampled) and law (SMC, NNSMC): the largest ``|q - q_RK4|``
   [rad] over the run against RK4 at ``--substeps`` per 1 ms period (a quarter of that per
   0.2 ms sample of the 5 kHz sampled loop), with the change from half as many, with the kinks
   located and by the rule before issue 26 (no kink located, its tolerances), and the
   time ratio of the two (best of 3): the table of :mod:`nnsmc_pin.studies.bench_accuracy`.
2. The run's own sensitivity: how far a start moved by 1e-12 rad moves ``q`` (the kinks located).
3. Valve SMC and torque-loop NNSMC with the rule's three parts apart: the kinks located, the relative
   tolerance, the absolute tolerances.
4. The two engines on the same runs with the kinks located: the largest ``|q|`` difference [rad]
   over ``--python-duration`` s.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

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


def table(duration: float, substeps: int, repeats: int) -> None:
    print(f"1. accuracy against RK4 over {duration:g} s")
    print(markdown(accuracy_table(duration, substeps, repeats, per_period=True), duration))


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
    print(f"3. the rule's three parts apart, over {duration:g} s against RK4 at {substeps}")
    window, rtol, atol = RULE_NOW
    _, rtol_before, atol_before = RULE_BEFORE
    parts = (
        ("before", RULE_BEFORE),
        ("kinks located", (window, rtol_before, atol_before)),
        (f"rtol {rtol:g}", (1.0, rtol, atol_before)),
        ("atol now", (1.0, rtol_before, atol)),
        ("now (all three)", RULE_NOW),
    )
    for loop, law in (("valve", "smc"), ("torque", "nnsmc")):
        scenario = accuracy_scenario(loop)
        reference = converged_rk4(scenario, law, duration, substeps).q
        for name, rule in parts:
            q, _ = bench_run(scenario, law, duration, rule=rule)
            error = float(np.abs(q - reference).max())
            print(f"   {loop:>7s} {law:>5s} {name:>16s}: {error:.1e} rad")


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
