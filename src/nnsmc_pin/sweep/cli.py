"""The ``nnsmc-pin sweep`` subcommand: run a spec, write the table and figures, print a summary."""

from __future__ import annotations

import argparse
import contextlib
import os
import shlex
import sys
from pathlib import Path
from typing import Any

from nnsmc_pin.arguments import PROG, positive_int
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.outputs import (
    MAX_GAINS_PER_JOINT,
    MEASURED_PER_JOINT,
    SIGNALS_PER_JOINT,
    check_log_size,
    check_no_overwrite,
    check_output_dir,
    estimate_log_bytes,
    write_manifest,
)
from nnsmc_pin.simulation.simulator import ENGINES
from nnsmc_pin.sweep.definition import SweepSpec, check_sweep_work
from nnsmc_pin.sweep.loading import load_sweep_spec
from nnsmc_pin.sweep.runner import DEFAULT_CHUNK_SIZE, run_path, run_sweep
from nnsmc_pin.sweep.table import format_summary, tidy_rows, write_table


def add_sweep_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``sweep`` to the ``nnsmc-pin`` subcommands; it runs :func:`sweep_main`."""
    parser = subparsers.add_parser(
        "sweep",
        help="run a robustness sweep (controllers x payload x model error x friction x noise)",
        description="Run every point of a sweep spec, resuming from the runs already saved in --out.",
    )
    parser.add_argument("spec", help="sweep spec TOML file, or a bundled spec name (sweep-paper)")
    parser.add_argument("--out", required=True, help="sweep directory (runs/, table.csv, figures)")
    parser.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help="local worker processes, >= 1 (default: all cores)",
    )
    parser.add_argument(
        "--dask-scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask distributed cluster, e.g. tcp://host:8786",
    )
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.add_argument(
        "--retry-failed", action="store_true", help="run again the runs saved as diverged or failed"
    )
    parser.add_argument(
        "--engine",
        choices=ENGINES,
        default="auto",
        help="native (the compiled kernel), python (the reference loop), or auto (default: "
        "native where supported)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="write into an --out that holds another command's results (see nnsmc-pin.json)",
    )
    parser.set_defaults(run=sweep_main, interrupted=sweep_interrupted)
    return parser


def _check_sweep_memory(spec: SweepSpec, workers: int | None) -> None:
    """Refuse a sweep whose runs in flight would not fit in memory (a sweep keeps no logs)."""
    scenario = spec.scenario
    joints = load_robot(scenario.robot).nv
    arrays = SIGNALS_PER_JOINT + MAX_GAINS_PER_JOINT + MEASURED_PER_JOINT
    log_period = scenario.log_period or scenario.dt
    in_flight = min(spec.size, DEFAULT_CHUNK_SIZE * (workers or os.cpu_count() or 1))
    estimate = estimate_log_bytes(spec.duration, log_period, joints, arrays, in_flight)
    check_log_size(
        estimate,
        f"{in_flight} runs in flight x {joints} joints x {arrays} arrays over {spec.duration:g} s, "
        f"logged every {log_period:g} s",
    )


def sweep_interrupted(args: argparse.Namespace) -> str:
    """The line printed when a sweep is interrupted: runs saved, and the command that resumes."""
    rerun = f"{PROG} {shlex.join(args.argv)}"
    spec = getattr(args, "spec_loaded", None)
    if spec is None:
        return f"no run was started; run `{rerun}` to start the sweep."
    out = Path(args.out)
    saved = sum(run_path(out, run).is_file() for run in spec.runs())
    return (
        f"{saved} of {spec.size} runs are saved in {out / 'runs'}; resume with `{rerun}` "
        "(it skips the saved runs)."
    )


def _client(address: str) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``, or a one-line error."""
    try:
        from distributed import Client
    except ImportError as e:
        raise ConfigurationError(
            "--dask-scheduler needs dask.distributed: pip install 'nnsmc-pin[dask]'."
        ) from e
    try:
        return Client(address, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as e:
        raise ConfigurationError(
            f"Cannot reach the Dask scheduler at {address!r} within {CONNECT_TIMEOUT:g} s "
            f"({' '.join(str(e).split()) or type(e).__name__}); start it (`dask scheduler`) or "
            "check the address. Nothing was written."
        ) from e


CONNECT_TIMEOUT = 10.0
"""Seconds ``sweep --dask-scheduler`` waits for the scheduler."""


def sweep_main(args: argparse.Namespace) -> int:
    """Run the sweep of ``args.spec`` into ``args.out`` and print its summary.

    Returns 0, or 1 when every run failed (the table is written, nothing is ranked).
    """
    out = check_output_dir(args.out)
    if args.workers is not None and args.dask_scheduler is not None:
        raise ConfigurationError("Give --workers or --dask-scheduler, not both.")
    spec = load_sweep_spec(args.spec)
    # Without a manifest the folder is taken as an earlier sweep's: no other command writes these names.
    check_no_overwrite(out, "sweep", (), force=getattr(args, "force", False))
    if args.dask_scheduler is None:
        _check_sweep_memory(spec, args.workers)
    check_sweep_work(spec)
    progress = not getattr(args, "no_progress", False)
    retry = getattr(args, "retry_failed", False)
    engine = getattr(args, "engine", "auto")
    with contextlib.ExitStack() as stack:
        # The scheduler is reached before anything is written: an unreachable one leaves no folder.
        client = None
        if args.dask_scheduler is not None:
            client = stack.enter_context(_client(args.dask_scheduler))
        write_manifest(
            out,
            "sweep",
            spec=spec.name,
            spec_source=str(args.spec),
            runs=spec.size,
            duration=spec.duration,
            engine=engine,
            argv=list(getattr(args, "argv", [])),
        )
        args.spec_loaded = spec
        print(
            f"Sweep {spec.name}: {spec.size} runs of {spec.duration:g} s on scenario "
            f"{spec.scenario.name!r} ({spec.description})",
            flush=True,
        )
        outcome = run_sweep(
            spec,
            out,
            None if client is None else client.get_executor(pure=False),
            workers=args.workers,
            progress=progress,
            retry_failed=retry,
            engine=engine,
        )
    records = outcome.records
    paths = write_table(tidy_rows(records), out)
    print(
        f"\n{outcome.executed} runs computed in {outcome.elapsed:.1f} s "
        f"({outcome.runs_per_second:.2f} runs/s), {len(records) - outcome.executed} loaded; "
        f"table: {', '.join(str(p) for p in paths)}\n"
    )
    failed = [record for record in records if record.status != "ok"]
    if records and len(failed) == len(records):
        # Nothing to rank: no summary, no figures, and a code a script can see.
        print(
            f"{PROG}: error: all {len(records)} runs failed, so nothing is ranked; the first: "
            f"{failed[0].run.run_id}: {failed[0].status}: {' '.join(failed[0].error.split())} "
            f"(every run's error is in {out / 'table.csv'}). Fix the cause and rerun with "
            "--retry-failed.",
            file=sys.stderr,
            flush=True,
        )
        return 1
    print(format_summary(records))
    if not getattr(args, "no_plots", False):
        from nnsmc_pin.sweep.figures import save_sweep_figures

        figures = save_sweep_figures(records, out)
        print(f"\nFigures: {', '.join(str(p) for p in figures)}")
    sys.stdout.flush()
    return 0
