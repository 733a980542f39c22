"""Native vs Python over the whole 40 s of paper-sim, every registered law (not a speed benchmark).

Run: python benchmarks/bench_engine_agreement.py [--duration 40] [--laws pd,pdg,smc] [--no-sensitivity]

For each law, one Python run against the native engine with Pinocchio's calls (the same arithmetic)
and with the generated dynamics (the default): the largest position and velocity differences, whether
the integrators took the same steps, and the first logged time the positions differ by 1e-12 rad;
then how far a 1e-15 rad change of joint 1's start moves the Python run, for the laws whose
Dormand-Prince steps run across the control instants (``nnsmc_pin.studies.engine_agreement``).
The last column is the CPU time of the law's runs.
"""

from __future__ import annotations

import argparse
import time

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.registry import CONTROLLERS, make_controller
from nnsmc_pin.studies.engine_agreement import engine_agreement


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="[s]; the scenario's by default")
    parser.add_argument("--laws", default=",".join(CONTROLLERS), help="comma-separated law names")
    parser.add_argument("--no-sensitivity", action="store_true", help="skip the shifted-start runs")
    args = parser.parse_args()
    scenario = load_scenario("paper-sim")
    robot = load_robot(scenario.robot)
    print(
        f"{'law':<15s} {'steps':>14s} {'pinocchio: max |dq|':>21s} {'same steps':>11s} "
        f"{'generated: max |dq|':>21s} {'same steps':>11s} {'parts at [s]':>13s} "
        f"{'q0 + 1e-15':>11s} {'CPU [s]':>8s}"
    )
    for name in args.laws.split(","):
        # a law whose torque jumps at the instants restarts there: its steps never cross one
        crosses = not make_controller(name, robot, scenario.dt).torque_jumps
        start = time.process_time()
        row = engine_agreement(
            scenario,
            name,
            duration=args.duration,
            sensitivity=crosses and not args.no_sensitivity,
        )
        same, generated = row.gaps
        parting = "-" if generated.first_parting is None else f"{generated.first_parting:.3f}"
        change = "-" if row.sensitivity is None else f"{row.sensitivity:.2e}"
        print(
            f"{name:<15s} {row.steps['accepted']:>7d}/{row.steps['rejected']:<6d} "
            f"{same.position:>21.2e} {str(same.same_steps):>11s} {generated.position:>21.2e} "
            f"{str(generated.same_steps):>11s} {parting:>13s} {change:>11s} "
            f"{time.process_time() - start:8.0f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
