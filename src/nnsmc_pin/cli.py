"""The ``nnsmc-pin`` command line."""

from __future__ import annotations

import argparse
import math
import shlex
import sys
import textwrap
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from nnsmc_pin.arguments import (
    PROG,
    Parser,
    non_negative_int,
    non_negative_seconds,
    positive_int,
    positive_number,
    positive_seconds,
    robot_argument,
)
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
from nnsmc_pin.outputs import (
    MAX_GAINS_PER_JOINT,
    MEASURED_PER_JOINT,
    SIGNALS_PER_JOINT,
    check_log_size,
    check_no_overwrite,
    check_output_dir,
    check_output_file,
    estimate_log_bytes,
    write_manifest,
)
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.scenario import Scenario, bundled_scenarios, late_window, load_scenario
from nnsmc_pin.simulation.simulator import ENGINES
from nnsmc_pin.studies.experiment import run_comparison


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
            limits = result.torque_limit
            joints = ", ".join(
                f"joint {j + 1} in {100 * fraction[j]:.1f} % of the samples"
                + ("" if limits is None else f" (limit {limits[j]:g} N m)")
                for j in np.flatnonzero(fraction)
            )
            lines.append(f"warning: {result.controller} saturated its actuators: {joints}")
    return lines


PAPER_FIGURES = (
    "fig05_payload.png",
    "fig06-08_tracking.png",
    "fig06-08_errors.png",
    "fig09_gains.png",
    "fig10_slopes.png",
)
"""Files :func:`nnsmc_pin.plotting.save_paper_figures` may write (Figures 9-10 only for NNSMC)."""


def _check_logs(
    args: argparse.Namespace, scenario: Scenario, names: Sequence[str], disk: Path | None
) -> None:
    """Refuse a duration whose logs fit neither in memory nor (when ``disk``) on the disk."""
    robot = load_robot(scenario.robot)
    duration = args.duration or scenario.duration
    log_period = scenario.log_period or scenario.dt
    arrays = SIGNALS_PER_JOINT + MAX_GAINS_PER_JOINT
    arrays += MEASURED_PER_JOINT if scenario.measurement is not None else 0
    estimate = estimate_log_bytes(duration, log_period, robot.nv, arrays, len(names))
    what = (
        f"{len(names)} controller(s) x {robot.nv} joints x {arrays} arrays over {duration:g} s, "
        f"logged every {log_period:g} s"
    )
    check_log_size(estimate, what, disk)


def _run_and_save(
    args: argparse.Namespace,
    scenario: Scenario,
    names: Sequence[str],
    out: Path,
    figures: Sequence[str] = (),
) -> dict[str, SimulationResult]:
    """Check ``out``, simulate, then write the manifest, the results and the metrics."""
    files = [f"{name}.npz" for name in names] + ["metrics.csv", *figures]
    check_no_overwrite(out, args.command, files, names, args.force)
    _check_logs(args, scenario, names, out)
    duration = args.duration or scenario.duration
    late = late_window(scenario.windows, duration)
    if late is not None:
        raise ConfigurationError(
            f"Metric window {late[0]!r} of scenario {scenario.name!r} {late[1][:-1]}; lengthen "
            "--duration."
        )
    print(
        f"Simulating {', '.join(names)} on {scenario.name} ({duration:g} s, engine {args.engine})",
        flush=True,
    )
    start = time.perf_counter()
    results = run_comparison(scenario, names, args.duration, args.engine)
    print(
        f"Simulated {', '.join(names)} in {time.perf_counter() - start:.2f} s (engine {args.engine})",
        flush=True,
    )
    args.manifest = {
        "controllers": list(names),
        "scenario": scenario.name,
        "scenario_source": str(scenario.source),
        "robot": scenario.robot,
        "duration": duration,
        "engine": args.engine,
        "argv": list(args.argv),
    }
    # The manifest goes first, with the files the command may write: an interrupted write leaves
    # a folder that the same command may rewrite. It is rewritten with the files written at the end.
    write_manifest(out, args.command, **args.manifest, files=files)
    for name, result in results.items():
        result.save_npz(out / f"{name}.npz")
        args.written.append(f"{name}.npz")
    rows = metrics_rows(results.values(), windows=scenario.windows)
    write_metrics_csv(rows, out / "metrics.csv")
    args.written.append("metrics.csv")
    print(f"Scenario {scenario.name}: {scenario.description}")
    print(format_metrics(rows))
    for line in saturation_warnings(results.values()):
        print(line)
    print(f"\nWrote {', '.join(f'{name}.npz' for name in names)} and metrics.csv to {out}")
    return results


def _simulate(args: argparse.Namespace) -> int:
    if args.out is None:
        args.out = f"results/simulate-{args.controller}"
    out = check_output_dir(args.out)
    scenario = load_scenario(args.scenario)
    _run_and_save(args, scenario, [args.controller], out)
    write_manifest(out, args.command, **args.manifest, files=args.written)
    return 0


def _compare_scenario(args: argparse.Namespace) -> Scenario:
    """The scenario of ``compare``: ``--scenario``, with ``--robot`` in place of its robot."""
    robot = args.robot
    if robot is not None and args.scenario is None and not isinstance(robot, Path):
        if f"{robot}-sim" not in bundled_scenarios():
            raise ConfigurationError(
                f"No bundled scenario for robot {robot!r} (bundled: {bundled_scenarios()}). "
                f"Write a scenario TOML with robot = {robot!r} and per-joint gains (see "
                "ur5-sim.toml) and pass it with --scenario."
            )
        return load_scenario(f"{robot}-sim")
    scenario = load_scenario(args.scenario or "paper-sim")
    if robot is not None:
        scenario = load_scenario(args.scenario or "paper-sim", robot=str(robot))
    return scenario


def _compare(args: argparse.Namespace) -> int:
    out = check_output_dir(args.out)
    scenario = _compare_scenario(args)
    names = args.controllers or list(PAPER_CONTROLLERS)
    results = _run_and_save(args, scenario, names, out, PAPER_FIGURES)
    from nnsmc_pin.plotting import save_paper_figures

    figures = save_paper_figures(results, out)
    args.written.extend(path.name for path in figures)
    write_manifest(out, args.command, **args.manifest, files=args.written)
    print(f"Wrote figures {', '.join(path.name for path in figures)}")
    return 0


def _animate(args: argparse.Namespace) -> int:
    from nnsmc_pin.visualization.meshcat_scene import ArmTrack, animation_html

    out = check_output_file(args.out, (".html", ".htm"))
    if args.screenshot:
        check_output_file(args.screenshot, (".png",), "--screenshot")
    scenario = load_scenario(args.scenario)
    names = args.controllers or ["pd", "smc", "nnsmc"]
    _check_logs(args, scenario, names, None)
    print(f"Simulating {', '.join(names)} on {scenario.name} (engine {args.engine})", flush=True)
    results = list(run_comparison(scenario, names, args.duration, args.engine).values())
    tracks = [ArmTrack.from_result(result) for result in results]
    reference = ArmTrack.reference_of(results[0])
    html = animation_html(load_robot(scenario.robot), tracks, args.fps, reference, args.ghosts)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(html, encoding="utf-8")
    args.written.append(str(out))
    print(f"Wrote {out} ({len(html.encode()) / 1e6:.2f} MB): {', '.join(names)} and the reference")
    if args.screenshot:
        from nnsmc_pin.visualization.browser import screenshot

        png = screenshot(out, args.screenshot, virtual_time_ms=int(1000 * args.screenshot_time))
        print(f"Wrote {png}: headless Chromium at t = {args.screenshot_time:g} s of the animation")
    return 0


def _interrupted(args: argparse.Namespace) -> str:
    """What an interrupted simulate, compare, animate or check-model left behind, in one line."""
    if args.command == "check-model":
        return "check-model writes nothing."
    rerun = f"{PROG} {shlex.join(args.argv)}"
    where = getattr(args, "out", None)
    if not args.written:
        return f"nothing was written to {where}; run `{rerun}` to start again."
    return (
        f"stopped while writing to {where} (done: {', '.join(args.written)}); run `{rerun}` to "
        "write it all again."
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``nnsmc-pin``; its errors are one line, exit code 2."""
    parser = Parser(prog=PROG, description="Neural-network sliding mode control on Pinocchio.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    check = commands.add_parser(
        "check-model", help="print the Appendix A errata and check Pinocchio against it"
    )
    check.add_argument(
        "--states", type=positive_int, default=500, help="random states to compare (>= 1)"
    )
    check.add_argument(
        "--seed", type=non_negative_int, default=0, help="seed of the random states (>= 0)"
    )
    check.set_defaults(run=_check_model)

    simulate = commands.add_parser(
        "simulate",
        help="run one controller on a scenario",
        description="Run one controller on a scenario; write CONTROLLER.npz, metrics.csv and the "
        "manifest nnsmc-pin.json to --out.",
    )
    compare = commands.add_parser(
        "compare",
        help="run the PD / PDG / SMC / NNSMC comparison and write figures",
        description="Run several controllers on one scenario; write NAME.npz, metrics.csv, the "
        "paper's figures and the manifest nnsmc-pin.json to --out.",
    )
    simulate.add_argument(
        "--out",
        default=None,
        help="output folder (default: results/simulate-CONTROLLER, apart from compare's results)",
    )
    compare.add_argument("--out", default="results", help="output folder (default: results)")
    for sub in (simulate, compare):
        sub.add_argument(
            "--duration",
            type=positive_seconds,
            default=None,
            help="simulated time [s] (default: scenario)",
        )
        sub.add_argument(
            "--force",
            action="store_true",
            help="overwrite results in --out that another command wrote (see nnsmc-pin.json)",
        )
    simulate.add_argument("--scenario", default="paper-sim", help="bundled name or TOML path")
    simulate.add_argument("--controller", required=True, choices=list(CONTROLLERS))
    simulate.set_defaults(run=_simulate)
    compare.add_argument(
        "--scenario", default=None, help="bundled name or TOML path (default: paper-sim)"
    )
    compare.add_argument(
        "--robot",
        type=robot_argument,
        default=None,
        help="a robot name (ur5, panda: the bundled scenario ROBOT-sim) or a path ending in "
        ".urdf; with --scenario, or for a .urdf, it replaces the scenario's robot",
    )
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
    animate.add_argument("--out", default="animation.html", help="HTML file to write (ends in .html)")
    animate.add_argument(
        "--controllers",
        nargs="+",
        choices=list(CONTROLLERS),
        default=None,
        help="controllers shown side by side (default: pd smc nnsmc)",
    )
    animate.add_argument(
        "--fps", type=positive_number, default=10.0, help="frames per second (default 10)"
    )
    animate.add_argument("--duration", type=positive_seconds, default=None, help="simulated time [s]")
    animate.add_argument(
        "--ghosts", action="store_true", help="also draw the reference as translucent arms"
    )
    animate.add_argument(
        "--screenshot", default=None, metavar="PNG", help="also render a frame in headless Chromium"
    )
    animate.add_argument(
        "--screenshot-time",
        type=non_negative_seconds,
        default=24.0,
        help="animation time of that frame [s]",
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
    for sub in (check, simulate, compare, animate):
        sub.set_defaults(interrupted=_interrupted)

    from nnsmc_pin.sweep.cli import add_sweep_parser

    add_sweep_parser(commands)
    return parser


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split()) or type(error).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code.

    Exit codes: 0 on success, 1 when ``check-model`` finds a failing check, 2 for any error (one
    line on standard error, ``nnsmc-pin: error: ...``), 130 when interrupted (Ctrl-C).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as e:  # --help, or a usage error already printed as one line
        return e.code if isinstance(e.code, int) else int(e.code is not None)
    args.argv, args.written = argv, []
    try:
        return int(args.run(args))
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted: {args.interrupted(args)}", file=sys.stderr, flush=True)
        return 130
    except (NnsmcError, OSError) as e:
        print(f"{PROG}: error: {_one_line(e)}", file=sys.stderr, flush=True)
        return 2


if __name__ == "__main__":
    sys.exit(main())
