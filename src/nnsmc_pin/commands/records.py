"""``export-step`` and ``export-run``: a scenario's controller step and run as record files.

A C++ program reads them without Python (``nnsmc/realtime/record_file.hpp`` of the installed
library; ``examples/controller_loop`` runs the step against the run's plant): see
:mod:`nnsmc_pin.realtime.record_file`.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from nnsmc_pin.exceptions import OutputPathError
from nnsmc_pin.realtime import export_run, export_step, scenario_step_spec
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.studies.experiment import controller_run


def _output(path: str) -> Path:
    """``--out``: a file in a folder that exists, not a folder."""
    out = Path(path)
    if out.is_dir():
        raise OutputPathError(f"--out {path} is a folder; give a file name, e.g. {out / 'nnsmc.step'}.")
    if not out.parent.is_dir():
        raise OutputPathError(f"--out {path}: the folder {out.parent} does not exist; create it first.")
    return out


def export_step_command(args: argparse.Namespace) -> int:
    """``export-step``: the step of ``--controller`` on ``--scenario`` to ``--out``. Returns 0."""
    out = _output(args.out)
    spec = scenario_step_spec(
        args.scenario, args.controller, limits=not args.no_limits, dynamics=args.dynamics
    )
    export_step(spec, out)
    args.written.append(str(out))
    print(
        f"Wrote the {args.controller} step of {args.scenario} (dt {spec.dt:g} s, dynamics "
        f"{spec.dynamics.value}) to {out}"
    )
    return 0


def export_run_command(args: argparse.Namespace) -> int:
    """``export-run``: the run of ``--controller`` on ``--scenario`` to ``--out``. Returns 0."""
    out = _output(args.out)
    scenario = load_scenario(args.scenario)
    if args.dynamics is not None:
        scenario = replace(scenario, dynamics=args.dynamics)
    spec = controller_run(scenario, args.controller, duration=args.duration)
    export_run(spec, out)
    args.written.append(str(out))
    print(
        f"Wrote the {args.controller} run of {args.scenario} ({spec.timing.steps} periods of "
        f"{spec.timing.dt:g} s, mode {spec.timing.mode}) to {out}"
    )
    return 0
