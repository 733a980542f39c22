"""``excite`` and ``identify``: an excitation scenario to run, and a model identified from its logs.

``nnsmc-pin excite SCENARIO --out FILE.toml`` designs a Fourier excitation for the scenario's
robot (:func:`nnsmc_pin.identification.design_excitation`), checks it in the scenario's closed
loop with its SMC (:func:`nnsmc_pin.identification.closed_loop_check`) and writes a scenario that
``nnsmc-pin simulate`` runs. ``nnsmc-pin identify LOGS... --out DIR`` fits the logs
(:func:`nnsmc_pin.identification.identify`) and writes ``nominal.toml`` (for a scenario's
``[nominal] model``), ``model.urdf`` (when the robot's URDF is a file), ``report.txt``,
``report.json`` and the figures ``holdout_torque.png`` and ``parameter_confidence.png``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from nnsmc_pin.arguments import non_negative_int, positive_int, positive_number, robot_argument
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.identification import (
    ESTIMATORS,
    ExcitationLimits,
    closed_loop_check,
    design_excitation,
    identify,
    load_log,
    sampled_gain,
    write_excitation_scenario,
    write_nominal,
    write_urdf,
)
from nnsmc_pin.identification.excitation_design import CRITERIA
from nnsmc_pin.identification.model_out import urdf_source
from nnsmc_pin.model.robot import PAPER_ROBOT, load_robot
from nnsmc_pin.outputs import check_output_dir, check_output_file, write_manifest
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.simulator import ENGINES


def _say(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _fraction(text: str) -> float:
    value = float(text)
    if not 0.0 <= value <= 0.9:
        raise argparse.ArgumentTypeError(f"must be a fraction in [0, 0.9], got {text!r}")
    return value


def add_identification_parsers(commands: Any) -> None:
    """The ``excite`` and ``identify`` subcommands' parsers."""
    excite = commands.add_parser(
        "excite",
        help="design an excitation trajectory and write it as a scenario",
        description="Design a finite Fourier excitation for SCENARIO's robot within its joint "
        "limits (optimized for the base regressor's condition number or D-optimality), check it "
        "in the scenario's closed loop with its SMC, and write a scenario that `nnsmc-pin "
        "simulate` runs, with its table beside it.",
    )
    excite.add_argument("scenario", help="bundled name or TOML path of the loop that runs it")
    excite.add_argument("--out", required=True, help="the scenario file to write (.toml)")
    excite.add_argument(
        "--harmonics", type=positive_int, default=5, help="harmonics per joint (>= 2; 5)"
    )
    excite.add_argument("--period", type=positive_number, default=10.0, help="base period [s] (10)")
    excite.add_argument("--periods", type=positive_int, default=2, help="periods the scenario runs (2)")
    excite.add_argument("--criterion", choices=CRITERIA, default="condition", help="design criterion")
    excite.add_argument("--seed", type=non_negative_int, default=0, help="seed of the random start (0)")
    excite.add_argument(
        "--margin",
        type=float,
        default=0.1,
        help="fraction of each joint range kept free at both ends (0.1)",
    )
    excite.add_argument(
        "--velocity-fraction",
        type=positive_number,
        default=0.5,
        help="of the URDF velocity limits (0.5)",
    )
    excite.add_argument(
        "--acceleration", type=positive_number, default=5.0, help="largest acceleration [rad/s^2] (5)"
    )
    excite.add_argument(
        "--iterations", type=positive_int, default=100, help="optimizer iterations at most (100)"
    )
    excite.add_argument(
        "--no-check", action="store_true", help="skip the closed-loop check of the scenario's SMC"
    )
    excite.add_argument("--engine", choices=ENGINES, default="auto", help="engine of the check")
    excite.set_defaults(run=excite_command)

    ident = commands.add_parser(
        "identify",
        help="identify the robot's inertial and friction parameters from logs",
        description="Fit LOGS (results of `nnsmc-pin simulate`, or a user's .csv/.npz with the "
        "columns t, q1..qn, [v1..vn], tau1..taun in SI units) and write the model (nominal.toml "
        "for a scenario's [nominal] model, model.urdf), the report (report.txt, report.json) and "
        "figures to --out.",
    )
    ident.add_argument("logs", nargs="+", help="log files (.npz or .csv)")
    ident.add_argument("--out", required=True, help="output folder")
    ident.add_argument(
        "--robot",
        type=robot_argument,
        default=PAPER_ROBOT,
        help=f"the robot the logs are of: a name or a .urdf path (default {PAPER_ROBOT})",
    )
    ident.add_argument(
        "--estimator",
        choices=ESTIMATORS,
        default="log_cholesky",
        help="wls (base parameters, not kept physical), log_cholesky (consistent, no solver; "
        "default) or lmi (consistent, needs clarabel)",
    )
    ident.add_argument(
        "--friction",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="identify viscous and Coulomb friction per joint (default: yes)",
    )
    ident.add_argument(
        "--cutoff", type=positive_number, default=10.0, help="zero-phase low-pass cut-off [Hz] (10)"
    )
    ident.add_argument(
        "--holdout", type=_fraction, default=0.2, help="fraction of each log held out (0.2)"
    )
    ident.add_argument("--stride", type=positive_int, default=1, help="keep every N-th sample (1)")
    ident.set_defaults(run=identify_command)
    for sub in (excite, ident):
        sub.set_defaults(interrupted=_interrupted)


def _interrupted(args: argparse.Namespace) -> str:
    done = f" (done: {', '.join(args.written)})" if args.written else ""
    return f"stopped{done}; run the command again to write it all."


def excite_command(args: argparse.Namespace) -> int:
    """``excite``: design, check and write the excitation scenario. Returns 0."""
    out = check_output_file(args.out, (".toml",))
    if args.harmonics < 2:
        raise ConfigurationError(f"--harmonics must be >= 2, got {args.harmonics}.")
    if not 0.0 <= args.margin < 0.5:
        raise ConfigurationError(f"--margin must be in [0, 0.5), got {args.margin!r}.")
    scenario = load_scenario(args.scenario)
    robot = load_robot(scenario.robot)
    limits = ExcitationLimits.of_robot(robot, args.margin, args.velocity_fraction, args.acceleration)
    check = None
    if not args.no_check:

        def check(excitation: Any) -> tuple[bool, str]:
            ok, note = closed_loop_check(scenario, excitation, engine=args.engine)
            _say(f"check: {note}: {'ok' if ok else 'refused'}")
            return ok, note

    _say(
        f"designing a {args.harmonics}-harmonic excitation of {robot.name} over {args.period:g} s "
        f"({args.criterion}, at most {args.iterations} iterations)"
    )
    design = design_excitation(
        robot,
        limits,
        args.harmonics,
        args.period,
        args.criterion,
        args.seed,
        max_iterations=args.iterations,
        check=check,
        sampled_gain=sampled_gain(scenario),
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    scenario_file, table = write_excitation_scenario(args.scenario, design.excitation, out, args.periods)
    args.written += [str(scenario_file), str(table)]
    print(
        f"Wrote {scenario_file} and {table.name}: {args.periods} x {args.period:g} s, condition "
        f"number {design.condition_number:.4g}, {design.iterations} iterations"
        + (f", scaled {design.shrinks} times by the check" if design.shrinks else "")
        + f"; run it with `nnsmc-pin simulate --scenario {scenario_file} --controller smc`."
    )
    return 0


def identify_command(args: argparse.Namespace) -> int:
    """``identify``: fit the logs and write model, report and figures. Returns 0."""
    from nnsmc_pin.plotting.identification import save_identification_figures  # matplotlib: here only

    folder = check_output_dir(args.out)
    robot_source = str(args.robot)
    robot = load_robot(robot_source)
    logs = []
    for path in args.logs:
        _say(f"reading {path}")
        logs.append(load_log(path))
    run = identify(
        logs,
        robot,
        args.estimator,
        args.friction,
        args.cutoff,
        args.holdout,
        args.stride,
        progress=_say,
    )
    folder.mkdir(parents=True, exist_ok=True)
    estimate = run.estimate
    written = []
    provenance = {"logs": ", ".join(str(Path(p).resolve()) for p in args.logs)}
    if estimate.full is not None:
        written.append(write_nominal(estimate, folder / "nominal.toml", robot_source, provenance))
        try:
            written.append(write_urdf(urdf_source(robot_source), estimate, folder / "model.urdf"))
        except ConfigurationError as e:
            _say(f"no model.urdf: {e}")
    report_lines = [
        f"robot {robot.name}; {len(logs)} log(s); {estimate.samples} samples fitted",
        *(f"log: {d.source}" for d in logs),
        f"filtering: {json.dumps(run.training[0].filtering)}",
        *run.report.lines(),
    ]
    if run.holdout_rms is not None:
        report_lines.append(
            "held-out torque RMS [N m]: "
            + ", ".join(f"{j} {x:.4g}" for j, x in zip(robot.joint_names, run.holdout_rms, strict=True))
        )
    if estimate.consistency is not None:
        report_lines += ["physical consistency:", *("  " + x for x in estimate.consistency.lines())]
    text = folder / "report.txt"
    text.write_text("\n".join(report_lines) + "\n", encoding="utf-8")
    report = {
        **run.report.as_dict(),
        "robot": robot.name,
        "logs": [str(p) for p in args.logs],
        "filtering": run.training[0].filtering,
        "samples": estimate.samples,
        "holdout_rms": None if run.holdout_rms is None else run.holdout_rms.tolist(),
        "consistent": estimate.consistent if estimate.consistency is not None else None,
        "min_pseudo_inertia_eigenvalue": (
            None if estimate.consistency is None else estimate.consistency.min_eigenvalue
        ),
        "beta": np.asarray(estimate.beta).tolist(),
        "standard_errors": estimate.standard_errors.tolist(),
    }
    (folder / "report.json").write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    written += [text, folder / "report.json"]
    written += save_identification_figures(run, folder)
    write_manifest(folder, "identify", argv=args.argv, files=[p.name for p in written])
    args.written += [str(p) for p in written]
    print("\n".join(run.report.lines()))
    print(f"Wrote {', '.join(p.name for p in written)} to {folder}")
    return 0
