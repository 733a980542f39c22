"""``nnsmc-pin run-loop``: a registered controller, compiled, run against a plant over a link.

The controller's step is the scenario's (:func:`nnsmc_pin.realtime.scenario_step_spec`); the loop is
the kernel's (:mod:`nnsmc_pin.realtime.loop_runner`). Its log goes to ``OUT.log`` while it runs (the
ring beside it survives a ``kill -9``: :func:`nnsmc_pin.realtime.read_loop_log` reads both) and is
saved as the result ``OUT`` (``.npz``) at the end. Ctrl-C, SIGTERM and SIGHUP stop the loop cleanly:
it sends STOP to the plant, drains its log, saves it and says so in one line, and exits as every
command a signal stops does, 128 + the signal's number (130 for Ctrl-C, 143 for SIGTERM, 129 for
SIGHUP): the run it saved is whole, and the shell still sees what stopped it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from nnsmc_pin.arguments import PROG, non_negative_int, positive_int
from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.stop_signals import exit_code, heard, signal_name


def add_run_loop_parser(commands: Any) -> None:
    """The ``run-loop`` subcommand's parser."""
    loop = commands.add_parser(
        "run-loop",
        help="run a compiled controller against a plant over a link (real time or lockstep)",
        description="Run one registered controller, compiled, against the plant at --link (a "
        "`nnsmc-pin serve-plant`, or a driver that speaks the frame format); print the loop's "
        "report and save its log as a result.",
    )
    loop.add_argument(
        "--scenario", default="paper-exp", help="bundled name or TOML path (default: paper-exp)"
    )
    loop.add_argument("--controller", required=True, choices=list(CONTROLLERS))
    loop.add_argument(
        "--link", required=True, help="the plant's address: shm:NAME, udp:PORT or udp:PORT:PORT"
    )
    loop.add_argument(
        "--lockstep", action="store_true", help="wait for each frame (the plant must be lockstep)"
    )
    loop.add_argument(
        "--periods", type=non_negative_int, default=0, help="periods to run (0: until the plant ends)"
    )
    loop.add_argument("--out", default="loop.npz", help="the result to write (default: loop.npz)")
    loop.add_argument(
        "--priority", type=non_negative_int, default=80, help="SCHED_FIFO priority (0: do not ask)"
    )
    loop.add_argument(
        "--cpu", type=int, default=-1, help="pin the loop to this CPU (default -1: do not)"
    )
    loop.add_argument("--no-lock-memory", action="store_true", help="do not ask for mlockall")
    loop.add_argument(
        "--missed-frames",
        type=positive_int,
        default=20,
        help="consecutive missed frames that end safe (20)",
    )
    loop.add_argument(
        "--max-sequence-gap",
        type=non_negative_int,
        default=20,
        help="frames lost in one gap that end safe (20)",
    )
    loop.add_argument(
        "--dynamics", choices=("generated", "pinocchio"), default=None, help="the nominal model's terms"
    )
    loop.set_defaults(run=run_loop_command, interrupted=lambda args: "the loop was not started.")


def run_loop_command(args: argparse.Namespace) -> int:
    """``run-loop``: returns 0 after a clean end, 3 when the loop ended in its safe state."""
    from nnsmc_pin.realtime import CompiledStep, scenario_step
    from nnsmc_pin.realtime.compiled_step import step_spec
    from nnsmc_pin.realtime.loop_log import read_loop_log
    from nnsmc_pin.realtime.loop_runner import LoopEnd, LoopSpec, run_loop
    from nnsmc_pin.realtime.realtime_session import RealtimeRequest

    out = Path(args.out)
    if out.suffix != ".npz":
        out = out.with_name(out.name + ".npz")
    log = out.with_name(out.name + ".log")
    parts = scenario_step(args.scenario, args.controller)
    step = CompiledStep(
        step_spec(
            parts.controller,
            parts.reference,
            parts.limits,
            dynamics=args.dynamics or parts.scenario.dynamics,
        )
    )
    spec = LoopSpec(
        period=parts.scenario.dt,
        periods=args.periods,
        lockstep=args.lockstep,
        missed_frames=args.missed_frames,
        max_sequence_gap=args.max_sequence_gap,
        realtime=RealtimeRequest(args.priority, not args.no_lock_memory, args.cpu),
        log=str(log),
    )
    tty = sys.stderr.isatty()

    def progress(periods: int) -> None:
        if tty:
            print(f"\r{PROG} run-loop: {periods} periods", end="", file=sys.stderr, flush=True)

    report = run_loop(step, args.link, spec, progress)  # cli.main: SIGTERM, SIGHUP stop it as Ctrl-C
    if tty:
        print(file=sys.stderr)
    names = tuple(parts.controller.adapted_gains())
    result = read_loop_log(log, args.controller, parts.scenario.name, names)
    result.metadata["loop"] = {line.split(":")[0]: line for line in report.lines()}
    result.save_npz(out)
    log.unlink()
    log.with_name(log.name + ".ring").unlink(missing_ok=True)  # left by a drain that did not finish
    for line in report.lines():
        print(line)
    if report.end is LoopEnd.STOPPED:
        why = signal_name(heard())
        print(
            f"{PROG}: stopped by {why} after {report.periods} periods; the plant was sent STOP; "
            f"saved {out}"
        )
        return exit_code(heard())
    else:
        print(f"saved {out}")
    return 3 if report.end.safe else 0
