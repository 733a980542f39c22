"""The ``nnsmc-pin`` command line."""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
from collections.abc import Sequence

import numpy as np

from nnsmc_pin.exceptions import NnsmcError
from nnsmc_pin.model import ManipulatorParams, load_robot
from nnsmc_pin.model.appendix_a import ERRATA
from nnsmc_pin.model.consistency import condition_numbers, model_checks
from nnsmc_pin.simulation.scenario import load_scenario


def _check_model(args: argparse.Namespace) -> int:
    robot = load_robot()
    print(f"Errata of Appendix A and eq. (4) ({len(ERRATA)} entries)\n")
    for number, erratum in enumerate(ERRATA, 1):
        print(f"{number:2d}. {erratum.entry} [{erratum.kind}]")
        print(f"    printed:   {erratum.as_printed}")
        print(f"    corrected: {erratum.corrected}")
        for line in textwrap.wrap(erratum.evidence, 92):
            print(f"    {line}")
    print("\nChecks (Pinocchio vs corrected Appendix A, and model properties)\n")
    checks = model_checks(robot, ManipulatorParams(), args.states, args.seed)
    for check in checks:
        status = "ok  " if check.passed else "FAIL"
        print(
            f"  {status} {check.name}: {check.value:.3e} "
            f"({'>' if check.at_least else '<='} {check.tolerance:.0e})"
        )
    scenario = load_scenario("paper-sim")
    times = np.arange(0.0, scenario.duration, 0.01)
    cond = condition_numbers(robot, scenario.reference, times)
    worst = int(np.argmax(cond))
    print(
        f"\n  cond(M) along trajectory (44): max {cond[worst]:.4g} at t = {times[worst]:.2f} s, "
        f"median {np.median(cond):.4g}"
    )
    print(
        "  M is singular exactly where sin q2 = 0 and sin q3 = 0 (both links vertical); "
        f"q_d(0) is {math.degrees(scenario.reference(0.0).q[2]):.1f} deg from that set in q3."
    )
    failed = [check.name for check in checks if not check.passed]
    if failed:
        print(f"\n{len(failed)} check(s) FAILED: {failed}")
        return 1
    print("\nAll checks passed.")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``nnsmc-pin``."""
    parser = argparse.ArgumentParser(
        prog="nnsmc-pin", description="Neural-network sliding mode control on Pinocchio."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    check = commands.add_parser(
        "check-model", help="print the Appendix A errata and check Pinocchio against it"
    )
    check.add_argument("--states", type=int, default=500, help="random states to compare")
    check.add_argument("--seed", type=int, default=0, help="seed of the random states")
    check.set_defaults(run=_check_model)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args))
    except NnsmcError as e:
        print(f"nnsmc-pin: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
