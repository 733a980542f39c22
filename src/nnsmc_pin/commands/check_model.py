"""The ``check-model`` command: Appendix A's errata, and Pinocchio checked against the corrections."""

from __future__ import annotations

import argparse
import math
import textwrap

import numpy as np

from nnsmc_pin.model import ManipulatorParams, load_robot
from nnsmc_pin.model.appendix_a import ERRATA
from nnsmc_pin.model.consistency import (
    condition_numbers,
    model_checks,
    printed_coriolis_defects,
)
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.work_bounds import MAX_CHECK_STATES, check_work


def check_model(args: argparse.Namespace) -> int:
    """Print the errata and the checks; returns 1 when a check fails, else 0."""
    check_work(
        args.states, MAX_CHECK_STATES, "random states", f"--states {args.states}", "give fewer."
    )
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
    product, skew = printed_coriolis_defects(robot, ManipulatorParams(), args.states, args.seed)
    print(
        "\n  Appendix A's C as printed (C22 omitted, read as 0) is no valid factorization:\n"
        f"  max |C_printed v - C v| = {product:.3g} N m, max |N + N^T| = {skew:.3g} with "
        "N = Mdot - 2 C_printed\n  (both are 0 for Pinocchio's C)."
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
