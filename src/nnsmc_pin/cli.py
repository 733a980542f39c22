"""The ``nnsmc-pin`` command line."""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from nnsmc_pin.controllers.registry import CONTROLLERS, PAPER_CONTROLLERS
from nnsmc_pin.exceptions import ConfigurationError, NnsmcError
from nnsmc_pin.metrics import MetricsRow, metrics_rows, write_metrics_csv
from nnsmc_pin.model import ManipulatorParams, load_robot
from nnsmc_pin.model.appendix_a import ERRATA
from nnsmc_pin.model.consistency import (
    condition_numbers,
    model_checks,
    printed_coriolis_defects,
)
from nnsmc_pin.simulation.experiment import run_comparison
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.scenario import Scenario, bundled_scenarios, load_scenario
from nnsmc_pin.simulation.simulator import ENGINES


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


def format_metrics(rows: Sequence[MetricsRow]) -> str:
    """The metrics as a text table; errors in [deg] for reading, the CSV keeps SI units."""
    header = (
        f"{'controller':<10s} {'joint':>5s} {'window':<7s} {'rmse[deg]':>10s} {'max|e|[deg]':>11s} "
        f"{'itae[rad s^2]':>13s} {'effort[N2m2s]':>13s} {'tv[N m]':>10s} {'chatter[N m]':>12s} "
        f"{'sat[%]':>6s}"
    )
    lines = [header, "-" * len(header)]
    for row in rows:
        lines.append(
            f"{row.controller:<10s} {row.joint:>5d} {row.window:<7s} {math.degrees(row.rmse):>10.4f} "
            f"{math.degrees(row.max_abs):>11.4f} {row.itae:>13.4g} {row.effort:>13.4g} "
            f"{row.tv:>10.4g} {row.chattering:>12.4g} {100 * row.saturation:>6.1f}"
        )
    return "\n".join(lines)


def saturation_warnings(results: Iterable[SimulationResult]) -> list[str]:
    """One warning line per run whose actuators limited its commands."""
    lines = []
    for result in results:
        fraction = result.saturation
        if fraction.any():
            joints = ", ".join(
                f"joint {j + 1} {100 * fraction[j]:.1f} % (limit {result.torque_limit[j]:g} N m)"
                for j in np.flatnonzero(fraction)
                if result.torque_limit is not None
            )
            lines.append(
                f"warning: {result.controller} saturated its actuators: {joints} of the samples"
            )
    return lines


def _run_and_save(
    scenario: Scenario, names: Sequence[str], out: Path, duration: float | None, engine: str
) -> dict[str, SimulationResult]:
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    results = run_comparison(scenario, names, duration, engine)
    print(
        f"Simulated {', '.join(names)} in {time.perf_counter() - start:.2f} s (engine {engine})",
        flush=True,
    )
    for name, result in results.items():
        result.save_npz(out / f"{name}.npz")
    rows = metrics_rows(results.values(), windows=scenario.windows)
    write_metrics_csv(rows, out / "metrics.csv")
    print(f"Scenario {scenario.name}: {scenario.description}")
    print(format_metrics(rows))
    for line in saturation_warnings(results.values()):
        print(line)
    print(f"\nWrote {', '.join(f'{name}.npz' for name in names)} and metrics.csv to {out}")
    return results


def _simulate(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    _run_and_save(scenario, [args.controller], Path(args.out), args.duration, args.engine)
    return 0


def _compare(args: argparse.Namespace) -> int:
    if args.robot and not args.scenario:
        if f"{args.robot}-sim" not in bundled_scenarios():
            raise ConfigurationError(
                f"No bundled scenario for robot {args.robot!r} (bundled: {bundled_scenarios()}). "
                f"Write a scenario TOML with robot = {args.robot!r} and per-joint gains (see "
                "ur5-sim.toml) and pass it with --scenario."
            )
        args.scenario = f"{args.robot}-sim"
    scenario = load_scenario(args.scenario or "paper-sim")
    names = args.controllers or list(PAPER_CONTROLLERS)
    results = _run_and_save(scenario, names, Path(args.out), args.duration, args.engine)
    from nnsmc_pin.plotting import save_paper_figures

    figures = save_paper_figures(results, args.out)
    print(f"Wrote figures {', '.join(path.name for path in figures)}")
    return 0


def _animate(args: argparse.Namespace) -> int:
    from nnsmc_pin.visualization.meshcat_scene import ArmTrack, animation_html

    scenario = load_scenario(args.scenario)
    out = Path(args.out)
    names = args.controllers or ["pd", "smc", "nnsmc"]
    results = list(run_comparison(scenario, names, args.duration, args.engine).values())
    tracks = [ArmTrack.from_result(result) for result in results]
    reference = ArmTrack.reference_of(results[0])
    html = animation_html(load_robot(scenario.robot), tracks, args.fps, reference, args.ghosts)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(html, encoding="utf-8")
    print(f"Wrote {out} ({len(html.encode()) / 1e6:.2f} MB): {', '.join(names)} and the reference")
    if args.screenshot:
        from nnsmc_pin.visualization.browser import screenshot

        png = screenshot(out, args.screenshot, virtual_time_ms=int(1000 * args.screenshot_time))
        print(f"Wrote {png}: headless Chromium at t = {args.screenshot_time:g} s of the animation")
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

    simulate = commands.add_parser("simulate", help="run one controller on a scenario")
    compare = commands.add_parser(
        "compare", help="run the PD / PDG / SMC / NNSMC comparison and write figures"
    )
    for sub in (simulate, compare):
        sub.add_argument("--out", default="results", help="output folder (default: results)")
        sub.add_argument(
            "--duration", type=float, default=None, help="simulated time [s] (default: scenario)"
        )
    simulate.add_argument("--scenario", default="paper-sim", help="bundled name or TOML path")
    simulate.add_argument("--controller", required=True, choices=list(CONTROLLERS))
    simulate.set_defaults(run=_simulate)
    compare.add_argument(
        "--scenario", default=None, help="bundled name or TOML path (default: paper-sim)"
    )
    compare.add_argument("--robot", default=None, help="use the bundled scenario ROBOT-sim")
    compare.add_argument(
        "--controllers",
        nargs="+",
        choices=list(CONTROLLERS),
        default=None,
        help="controllers to compare (default: all)",
    )
    compare.set_defaults(run=_compare)

    animate = commands.add_parser(
        "animate", help="write a self-contained HTML animation of several controllers' runs"
    )
    animate.add_argument("--scenario", default="paper-sim", help="bundled name or TOML path")
    animate.add_argument("--out", default="animation.html", help="HTML file to write")
    animate.add_argument(
        "--controllers",
        nargs="+",
        choices=list(CONTROLLERS),
        default=None,
        help="controllers shown side by side (default: pd smc nnsmc)",
    )
    animate.add_argument("--fps", type=float, default=10.0, help="frames per second (default 10)")
    animate.add_argument("--duration", type=float, default=None, help="simulated time [s]")
    animate.add_argument(
        "--ghosts", action="store_true", help="also draw the reference as translucent arms"
    )
    animate.add_argument(
        "--screenshot", default=None, metavar="PNG", help="also render a frame in headless Chromium"
    )
    animate.add_argument(
        "--screenshot-time", type=float, default=24.0, help="animation time of that frame [s]"
    )
    animate.set_defaults(run=_animate)
    for sub in (simulate, compare, animate):
        sub.add_argument(
            "--engine",
            choices=ENGINES,
            default="auto",
            help="native (the compiled kernel), python (the reference loop), or auto (default: "
            "native where supported)",
        )

    from nnsmc_pin.sweep.cli import add_sweep_parser

    add_sweep_parser(commands)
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
