"""The ``nnsmc-pin`` command line: its parser, and the entry point that runs a command.

The commands themselves are :mod:`nnsmc_pin.commands`' (and :mod:`nnsmc_pin.sweep.cli`'s).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence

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
from nnsmc_pin.commands.check_model import check_model
from nnsmc_pin.commands.experiments import animate_command, compare_command, simulate_command
from nnsmc_pin.commands.identification import add_identification_parsers
from nnsmc_pin.commands.records import export_run_command, export_step_command
from nnsmc_pin.commands.run_loop import add_run_loop_parser
from nnsmc_pin.commands.serve_plant import add_serve_plant_parser
from nnsmc_pin.controllers.registry import CONTROLLERS, PAPER_CONTROLLERS
from nnsmc_pin.exceptions import NnsmcError
from nnsmc_pin.simulation.generated_dynamics import DYNAMICS
from nnsmc_pin.simulation.simulator import ENGINES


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
    check.set_defaults(run=check_model)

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
        sub.add_argument(
            "--compress",
            action="store_true",
            help="deflate the NAME.npz files: about half the size, 20x slower to write",
        )
    simulate.add_argument("--scenario", default="paper-sim", help="bundled name or TOML path")
    simulate.add_argument("--controller", required=True, choices=list(CONTROLLERS))
    simulate.set_defaults(run=simulate_command)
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
        help=f"controllers to compare (default: the paper's {' '.join(PAPER_CONTROLLERS)})",
    )
    compare.set_defaults(run=compare_command)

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
    animate.set_defaults(run=animate_command)
    for sub in (simulate, compare, animate):
        sub.add_argument(
            "--engine",
            choices=ENGINES,
            default="auto",
            help="native (the compiled kernel), python (the reference loop), or auto (default: "
            "native where supported)",
        )
        sub.add_argument(
            "--dynamics",
            choices=DYNAMICS,
            default=None,
            help="the native engine's rigid-body terms: generated (Pinocchio's algorithms "
            "generated as C for the model, cached) or pinocchio (its generic algorithms); default: "
            "the scenario's dynamics key, else generated where it builds",
        )
    exports = []
    for name, what, run in (
        ("export-step", "a controller's real-time step", export_step_command),
        ("export-run", "a run (plant, drive, start state, periods)", export_run_command),
    ):
        sub = commands.add_parser(
            name,
            help=f"write {what} as a record file for C++ (nnsmc/realtime/record_file.hpp)",
            description=f"Write {what} of a scenario as a record file, which the installed C++ "
            "library reads without Python (nnsmc::load_record); see examples/controller_loop.",
        )
        sub.add_argument("--scenario", default="paper-exp", help="bundled name or TOML path")
        sub.add_argument("--controller", required=True, choices=list(CONTROLLERS))
        sub.add_argument("--out", required=True, help="the record file to write")
        sub.add_argument(
            "--dynamics",
            choices=DYNAMICS,
            default=None,
            help="the models' rigid-body terms (default: the scenario's, else generated where it "
            "builds); a generated library is named by its path in the cache",
        )
        sub.set_defaults(run=run)
        exports.append(sub)
    exports[0].add_argument(
        "--no-limits", action="store_true", help="no torque or rate limits in the step"
    )
    exports[1].add_argument(
        "--duration", type=positive_seconds, default=None, help="simulated time [s] (default: scenario)"
    )
    for sub in (check, simulate, compare, animate, *exports):
        sub.set_defaults(interrupted=_interrupted)

    add_run_loop_parser(commands)
    add_identification_parsers(commands)

    from nnsmc_pin.sweep.cli import add_sweep_parser

    add_sweep_parser(commands)
    add_serve_plant_parser(commands)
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
