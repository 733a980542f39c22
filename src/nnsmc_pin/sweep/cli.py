"""The ``nnsmc-pin sweep`` subcommand: run a spec, write the table and figures, print a summary."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.simulation.simulator import ENGINES
from nnsmc_pin.sweep.runner import run_sweep
from nnsmc_pin.sweep.spec import load_sweep_spec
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
        "--workers", type=int, default=None, help="local worker processes (default: all cores)"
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
    parser.set_defaults(run=sweep_main)
    return parser


def sweep_main(args: argparse.Namespace) -> int:
    """Run the sweep of ``args.spec`` into ``args.out`` and print its summary. Returns 0."""
    spec = load_sweep_spec(args.spec)
    out = Path(args.out)
    if args.workers is not None and args.dask_scheduler is not None:
        raise ConfigurationError("Give --workers or --dask-scheduler, not both.")
    print(
        f"Sweep {spec.name}: {spec.size} runs of {spec.duration:g} s on scenario "
        f"{spec.scenario.name!r} ({spec.description})",
        flush=True,
    )
    progress = not getattr(args, "no_progress", False)
    retry = getattr(args, "retry_failed", False)
    engine = getattr(args, "engine", "auto")
    if args.dask_scheduler is not None:
        try:
            from distributed import Client
        except ImportError as e:
            raise ConfigurationError(
                "--dask-scheduler needs dask.distributed: pip install 'nnsmc-pin[dask]'."
            ) from e
        with Client(args.dask_scheduler) as client:
            outcome = run_sweep(
                spec,
                out,
                client.get_executor(pure=False),
                progress=progress,
                retry_failed=retry,
                engine=engine,
            )
    else:
        outcome = run_sweep(
            spec,
            out,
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
    print(format_summary(records))
    if not getattr(args, "no_plots", False):
        from nnsmc_pin.sweep.figures import save_sweep_figures

        figures = save_sweep_figures(records, out)
        print(f"\nFigures: {', '.join(str(p) for p in figures)}")
    sys.stdout.flush()
    return 0
