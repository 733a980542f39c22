"""Robustness sweeps: grids of runs through any executor, saved run by run, as one tidy table."""

from nnsmc_pin.sweep.axes import AXES, HYDRAULIC_AXES
from nnsmc_pin.sweep.builder import make_sweep
from nnsmc_pin.sweep.controller_entry import ControllerEntry
from nnsmc_pin.sweep.definition import SweepSpec
from nnsmc_pin.sweep.execution import METRIC_NAMES, execute_chunk, execute_run
from nnsmc_pin.sweep.executors import SerialExecutor, local_executor
from nnsmc_pin.sweep.loading import load_sweep_spec, parse_sweep_spec
from nnsmc_pin.sweep.record import RunRecord
from nnsmc_pin.sweep.runner import SweepOutcome, run_sweep
from nnsmc_pin.sweep.sweep_run import SweepRun
from nnsmc_pin.sweep.table import (
    TABLE_COLUMNS,
    controller_summary,
    format_summary,
    read_table,
    run_scores,
    tidy_rows,
    wins_by,
    write_table,
)

__all__ = [
    "AXES",
    "ControllerEntry",
    "HYDRAULIC_AXES",
    "METRIC_NAMES",
    "RunRecord",
    "SerialExecutor",
    "SweepOutcome",
    "SweepRun",
    "SweepSpec",
    "TABLE_COLUMNS",
    "controller_summary",
    "execute_chunk",
    "execute_run",
    "format_summary",
    "load_sweep_spec",
    "local_executor",
    "make_sweep",
    "parse_sweep_spec",
    "read_table",
    "run_scores",
    "run_sweep",
    "tidy_rows",
    "wins_by",
    "write_table",
]
