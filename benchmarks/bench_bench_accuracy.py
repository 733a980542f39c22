"""The hydraulic bench's accuracy at its kinks (issue 26 §2) and its cost, measured in this process.

Run:  python benchmarks/bench_bench_accuracy.py [--duration 20] [--python-duration 1]

Figures:
1. Per inner-loop mode (valve, torque, sampled) and law (SMC, NNSMC): the largest ``|q - q_RK4|``
   [rad] over the run against converged RK4 (its steps per 1 ms period and its last change), with
   the kinks located and with the error control alone (``kink_window = 1``, the rule before issue
   26), and the time ratio of the two (best of 3, this process): the table of
   :mod:`nnsmc_pin.studies.bench_accuracy`.
2. The two engines on the same runs with the kinks located: the largest ``|q|`` difference [rad]
   over ``--python-duration`` s.
"""

from __future__ import annotations

import argparse

import numpy as np

from nnsmc_pin.studies.bench_accuracy import (
    LAWS,
    LOOPS,
    accuracy_scenario,
    accuracy_table,
    bench_run,
    markdown,
)


def engines(duration: float) -> None:
    print(f"2. native against Python, kinks located, largest |q| difference over {duration:g} s")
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
    parser.add_argument("--python-duration", type=float, default=1.0, help="[s] of the engine runs")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per rule")
    args = parser.parse_args()
    print(f"1. accuracy against converged RK4 over {args.duration:g} s")
    print(markdown(accuracy_table(args.duration, repeats=args.repeats), args.duration))
    engines(args.python_duration)


if __name__ == "__main__":
    main()
