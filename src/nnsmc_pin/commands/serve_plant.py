"""The ``serve-plant`` command: a scenario's plant served over a plant link, its log saved as npz.

The plant of ``--scenario`` (torque sources, or the hydraulic bench of ``paper-bench``) is served over
``--link`` (``shm:NAME`` or ``udp:PORT``) in lockstep (``--lockstep``: it waits for each command, a
deterministic run) or in real time (:mod:`nnsmc_pin.realtime.plant_server`), until its last period, a
STOP command, ``--command-timeout`` without a command, a fault, or Ctrl-C, SIGTERM or SIGHUP (exit
128 + the signal). Each ends with one line, and the periods served are saved to ``--out``, readable
by ``SimulationResult.load_npz``.
"""

from __future__ import annotations

import argparse
import sys
import time

from nnsmc_pin.arguments import (
    PROG,
    non_negative_int,
    non_negative_seconds,
    positive_int,
    positive_seconds,
)
from nnsmc_pin.commands.report import progress_bar
from nnsmc_pin.outputs import check_output_file
from nnsmc_pin.realtime.plant_link import plant_link
from nnsmc_pin.realtime.plant_server import ServeEnd, ServeMode, plant_run, serve_plant
from nnsmc_pin.realtime.realtime_session import RealtimeRequest
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.stop_signals import exit_code, heard


def serve_plant_command(args: argparse.Namespace) -> int:
    """``serve-plant``: 0 when the run finished or a STOP ended it, 128 + a stopping signal, else 1.

    A signal's code is 130 for Ctrl-C, 143 for SIGTERM and 129 for SIGHUP.
    """
    out = check_output_file(args.out, (".npz",))
    scenario = load_scenario(args.scenario)
    spec = plant_run(scenario, args.duration)
    mode = ServeMode.LOCKSTEP if args.lockstep else ServeMode.REAL_TIME
    steps = spec.timing.steps
    link = plant_link(args.link)
    print(
        f"Serving the plant of {scenario.name} on {args.link} ({mode.value}, {steps} periods of "
        f"{spec.timing.dt:g} s)",
        flush=True,
    )
    start = time.perf_counter()
    with progress_bar("serving") as bar:
        served = serve_plant(
            spec,
            link,
            mode,
            watchdog_periods=args.watchdog,
            brake=args.brake,
            command_timeout=args.command_timeout,
            realtime=RealtimeRequest(args.priority, not args.no_lock_memory, args.cpu),
            progress=None if bar is None else (lambda periods: bar(periods / steps)),
        )
    del link  # the shared-memory name is removed here
    served.result.manifest = {"command": args.command, "out": str(out), "argv": list(args.argv)}
    served.result.save_npz(out)
    args.written.append(out.name)
    wall = time.perf_counter() - start
    counts = (
        f"{served.periods} of {steps} periods in {wall:.2f} s, {served.safe_periods} safe, "
        f"{served.missed_commands} missed, {served.late_periods} late"
    )
    if served.end is ServeEnd.CANCELLED:
        print(f"{PROG}: interrupted: served {counts}; wrote {out}", file=sys.stderr, flush=True)
        return exit_code(heard())
    if served.end in (ServeEnd.FINISHED, ServeEnd.STOPPED):
        print(f"Served {counts} ({served.end.name.lower()}); wrote {out}", flush=True)
        return 0
    why = served.fault if served.end is ServeEnd.FAULT else "no command came within --command-timeout"
    print(
        f"{PROG}: error: the plant stopped after {counts}: {why}; wrote {out}",
        file=sys.stderr,
        flush=True,
    )
    return 1


def add_serve_plant_parser(commands: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``serve-plant`` subcommand's parser."""
    serve = commands.add_parser(
        "serve-plant",
        help="serve a scenario's plant over a plant link to a controller in another process",
        description="Serve the plant of a scenario (any sampled run: paper-exp, paper-bench, a TOML "
        "path) over a plant link, in lockstep or real time; save its log to --out.",
    )
    serve.add_argument("--scenario", default="paper-bench", help="bundled name or TOML path")
    serve.add_argument("--link", required=True, help="shm:NAME or udp:PORT (the controller on PORT + 1)")
    serve.add_argument(
        "--lockstep",
        action="store_true",
        help="wait for the command of each period (deterministic); default: real time",
    )
    serve.add_argument("--out", default="plant.npz", help="the plant's log (.npz; default plant.npz)")
    serve.add_argument("--duration", type=positive_seconds, default=None, help="served time [s]")
    serve.add_argument(
        "--watchdog",
        type=positive_int,
        default=20,
        help="real time: periods without a new command before the plant latches safe (default 20)",
    )
    serve.add_argument(
        "--brake",
        type=float,
        default=0.0,
        help="torque sources' damping brake when latched safe [N m s/rad] (default 0: torque off)",
    )
    serve.add_argument(
        "--command-timeout",
        type=non_negative_seconds,
        default=0.0,
        help="end the run when no command comes for this long [s] (default 0: wait without bound)",
    )
    serve.add_argument(
        "--priority",
        type=non_negative_int,
        default=80,
        help="real time: SCHED_FIFO priority (0: do not ask)",
    )
    serve.add_argument(
        "--cpu", type=int, default=-1, help="real time: pin the plant to this CPU (-1: do not)"
    )
    serve.add_argument(
        "--no-lock-memory", action="store_true", help="real time: do not ask for mlockall"
    )
    serve.set_defaults(
        run=serve_plant_command,
        interrupted=lambda args: "the plant was not served; nothing was written.",
    )
    return serve
