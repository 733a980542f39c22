"""The ``simulate``, ``compare`` and ``animate`` commands: controllers run on a scenario, and saved."""

from __future__ import annotations

import argparse
import math
import shutil
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path

from nnsmc_pin.commands.figure_workers import FigureWorkers
from nnsmc_pin.commands.report import (
    format_metrics,
    progress_bar,
    rows_and_empty_windows,
    saturation_warnings,
)
from nnsmc_pin.controllers.registry import PAPER_CONTROLLERS
from nnsmc_pin.exceptions import ConfigurationError, LogSizeError, NnsmcError, SchemaError
from nnsmc_pin.machine import physical_memory
from nnsmc_pin.metrics import write_metrics_csv
from nnsmc_pin.model import load_robot
from nnsmc_pin.outputs import (
    MAX_GAINS_PER_JOINT,
    MEASURED_PER_JOINT,
    SIGNALS_PER_JOINT,
    check_log_size,
    check_no_overwrite,
    check_output_dir,
    check_output_file,
    estimate_log_bytes,
    nearest_existing,
    remove_previous_outputs,
    write_manifest,
)
from nnsmc_pin.scenario.scenario import (
    Scenario,
    bundled_scenarios,
    load_scenario,
    short_metric_window,
)
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.studies.experiment import run_comparison
from nnsmc_pin.whole_files import write_text_whole

PAPER_FIGURES = (
    "fig05_payload.png",
    "fig06-08_tracking.png",
    "fig06-08_errors.png",
    "fig09_gains.png",
    "fig10_slopes.png",
    "hydraulics.png",
)
"""Files :func:`nnsmc_pin.plotting.save_paper_figures` may write (Figures 9-10 only for NNSMC,
the hydraulics figure only on the bench)."""


def check_logs(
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


def _count(n: int) -> str:
    return f"{n:,}" if n < 10**12 else f"{n:.3g}"


def _megabytes(size: float) -> str:
    return f"{size / 1e6:,.0f} MB" if size < 1e12 else f"{size / 1e12:.3g} TB"


def _span(seconds: float) -> str:
    for unit, length in (("years", 3.15e7), ("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= length:
            return f"{seconds / length:.3g} {unit}"
    return f"{seconds:.2g} s"


def check_animation(
    args: argparse.Namespace, scenario: Scenario, names: Sequence[str], out: Path
) -> None:
    """Refuse, before simulating, an animation with too many frames or an HTML file that won't fit.

    The frame cap and the size estimate are :mod:`nnsmc_pin.visualization.animation_size`'s; the
    file must fit on the disk of ``out`` and its building in memory.
    """
    from nnsmc_pin.visualization.animation_size import (
        MAX_ANIMATION_FRAMES,
        SECONDS_PER_ARM_FRAME,
        animation_frames,
        estimate_animation_bytes,
    )

    duration = args.duration or scenario.duration
    log_period = scenario.log_period or scenario.dt
    end = max(duration - log_period, 0.0)  # the last logged sample
    frames = animation_frames(end, args.fps)
    arms = len(names) * (2 if args.ghosts else 1)
    size, memory = estimate_animation_bytes(load_robot(scenario.robot), frames, arms)
    what = f"{frames:,} frames of {arms} arm(s) at --fps {args.fps:g}"
    if frames > MAX_ANIMATION_FRAMES:
        build = frames * arms * SECONDS_PER_ARM_FRAME
        highest = math.floor((MAX_ANIMATION_FRAMES - 1) / end * 100) / 100 if end > 0 else args.fps
        raise ConfigurationError(
            f"--fps {args.fps:g} over {duration:g} s makes {_count(frames)} frames, more than the "
            f"{MAX_ANIMATION_FRAMES:,} an animation may have (about {_span(build)} to build and "
            f"{_megabytes(size)} of HTML); use --fps {highest:g} or less, or a shorter --duration."
        )
    available = physical_memory()
    if available is not None and memory > available:
        raise LogSizeError(
            f"Building the animation ({what}) would take about {memory / 2**30:.3g} GiB, more than "
            f"this machine's {available / 2**30:.3g} GiB of memory; lower --fps or --duration.",
            memory,
            available,
        )
    where = nearest_existing(out.parent)
    free = shutil.disk_usage(where).free
    if size > free:
        raise LogSizeError(
            f"The animation ({what}) would take about {size / 1e6:,.0f} MB, but only "
            f"{free / 1e6:,.0f} MB are free on the disk of {str(where)!r}; lower --fps or "
            "--duration, or pass an --out on a larger disk.",
            size,
            free,
        )


def run_and_save(
    args: argparse.Namespace,
    scenario: Scenario,
    names: Sequence[str],
    out: Path,
    figures: Sequence[str] = (),
    saved: Callable[[Mapping[str, Path]], None] | None = None,
) -> dict[str, SimulationResult]:
    """Check ``out``, simulate, then write the manifest, the results and the metrics.

    ``saved``, when given, is called with the ``.npz`` file of each run, by controller name, as
    soon as they are written, before the metrics.
    """
    files = [f"{name}.npz" for name in names] + ["metrics.csv", *figures]
    check_no_overwrite(out, args.command, files, names, args.force)
    check_logs(args, scenario, names, out)
    duration = args.duration or scenario.duration
    short = short_metric_window(scenario.windows, duration, scenario.log_period or scenario.dt)
    if short is not None:
        raise ConfigurationError(
            f"Metric window {short[0]!r} of scenario {scenario.name!r} {short[1]}; lengthen --duration."
        )
    print(
        f"Simulating {', '.join(names)} on {scenario.name} ({duration:g} s, engine {args.engine})",
        flush=True,
    )
    start = time.perf_counter()
    with progress_bar("simulating") as progress:
        results = run_comparison(scenario, names, args.duration, args.engine, progress=progress)
    ran = what_ran(results)
    print(
        f"Simulated {', '.join(names)} in {time.perf_counter() - start:.2f} s "
        f"(--engine {args.engine}; {'; '.join(f'{names}: {label}' for label, names in ran.items())})",
        flush=True,
    )
    args.manifest = {
        "controllers": list(names),
        "scenario": scenario.name,
        "scenario_source": str(scenario.source),
        "robot": scenario.robot,
        "duration": duration,
        "engine": args.engine,
        "ran": {name: _ran(result) for name, result in results.items()},
        "argv": list(args.argv),
    }
    # The previous run's files go first, then the manifest, with the files the command may write:
    # an interrupted write leaves a folder that the same command may rewrite. It is rewritten
    # with the files written at the end.
    remove_previous_outputs(out, args.command)
    write_manifest(out, args.command, **args.manifest, files=files)
    npz = {}
    for name, result in results.items():
        result.manifest = {"command": args.command, "out": str(out), **args.manifest}
        npz[name] = result.save_npz(out / f"{name}.npz", compress=args.compress)
        args.written.append(npz[name].name)
    if saved is not None:
        saved(npz)
    rows, empty = rows_and_empty_windows(results.values(), scenario.windows)
    write_metrics_csv(rows, out / "metrics.csv")
    args.written.append("metrics.csv")
    print(f"Scenario {scenario.name}: {scenario.description}")
    print(format_metrics(rows))
    for line in [*empty, *saturation_warnings(results.values())]:
        print(line)
    print(f"\nWrote {', '.join(f'{name}.npz' for name in names)} and metrics.csv to {out}")
    return results


def _ran(result: SimulationResult) -> str:
    """What ran a result: ``"native engine, generated dynamics"``, ``"python engine, ..."``."""
    dynamics = result.build.get("dynamics")
    engine = f"{result.engine} engine" if result.engine else "unknown engine"
    return engine + (f", {dynamics} dynamics" if dynamics else "")


def what_ran(results: Mapping[str, SimulationResult]) -> dict[str, str]:
    """The controllers by what ran them (engine and dynamics), for the line after the runs.

    ``--engine auto`` says what was asked for, not what ran: each run may fall back to the Python
    engine or to Pinocchio's algorithms.
    """
    ran: dict[str, list[str]] = {}
    for name, result in results.items():
        ran.setdefault(_ran(result), []).append(name)
    return {label: ", ".join(names) for label, names in ran.items()}


def simulate_command(args: argparse.Namespace) -> int:
    """``simulate``: one controller on a scenario, its results and metrics saved. Returns 0."""
    if args.out is None:
        args.out = f"results/simulate-{args.controller}"
    out = check_output_dir(args.out)
    scenario = with_dynamics(load_scenario(args.scenario), args)
    run_and_save(args, scenario, [args.controller], out)
    write_manifest(out, args.command, **args.manifest, files=args.written)
    return 0


def with_dynamics(scenario: Scenario, args: argparse.Namespace) -> Scenario:
    """``scenario`` with ``--dynamics`` in place of its ``dynamics`` key, when given."""
    return scenario if args.dynamics is None else replace(scenario, dynamics=args.dynamics)


def compare_scenario(args: argparse.Namespace) -> Scenario:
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
    name = args.scenario or "paper-sim"
    if robot is None:
        return load_scenario(name)
    # The robot's own faults and a scenario that does not fit it are the option's, not the line of
    # the scenario file whose robot it replaces.
    try:
        load_robot(str(robot))
    except NnsmcError as e:
        raise ConfigurationError(f"--robot {robot}: {e}") from e
    try:
        return load_scenario(name, robot=str(robot))
    except SchemaError as e:
        raise ConfigurationError(
            f"--robot {robot} does not fit scenario {name!r}, written for its own robot: {e} "
            "Pass a scenario written for this robot with --scenario."
        ) from e


def compare_command(args: argparse.Namespace) -> int:
    """``compare``: the paper's controllers (or ``--controllers``), saved with the figures. Returns 0."""
    out = check_output_dir(args.out)
    scenario = with_dynamics(compare_scenario(args), args)
    names = args.controllers or list(PAPER_CONTROLLERS)
    # The figure processes import matplotlib while the controllers run, and draw from the saved
    # results while the metrics are computed and printed.
    with FigureWorkers() as workers:
        run_and_save(args, scenario, names, out, PAPER_FIGURES, saved=lambda npz: workers.draw(npz, out))
        figures = workers.wait()
    args.written.extend(path.name for path in figures)
    write_manifest(out, args.command, **args.manifest, files=args.written)
    print(f"Wrote figures {', '.join(path.name for path in figures)}")
    return 0


def animate_command(args: argparse.Namespace) -> int:
    """``animate``: a meshcat HTML animation of the controllers (and a screenshot). Returns 0."""
    from nnsmc_pin.visualization.arm_track import ArmTrack
    from nnsmc_pin.visualization.meshcat_scene import animation_html

    out = check_output_file(args.out, (".html", ".htm"))
    if args.screenshot:
        check_output_file(args.screenshot, (".png",), "--screenshot")
        from nnsmc_pin.visualization.browser import find_chromium

        if find_chromium() is None:  # before anything is simulated or written
            raise ConfigurationError(
                "--screenshot needs headless Chromium, and none is installed (chromium, "
                "chromium-browser or google-chrome on the PATH): install it, e.g. `apt-get install "
                "chromium`, or drop --screenshot."
            )
    scenario = with_dynamics(load_scenario(args.scenario), args)
    names = args.controllers or ["pd", "smc", "nnsmc"]
    check_logs(args, scenario, names, None)
    check_animation(args, scenario, names, out)
    print(f"Simulating {', '.join(names)} on {scenario.name} (engine {args.engine})", flush=True)
    with progress_bar("simulating") as progress:
        results = list(
            run_comparison(scenario, names, args.duration, args.engine, progress=progress).values()
        )
    tracks = [ArmTrack.from_result(result) for result in results]
    reference = ArmTrack.reference_of(results[0])
    html = animation_html(load_robot(scenario.robot), tracks, args.fps, reference, args.ghosts)
    write_text_whole(out, html)
    args.written.append(str(out))
    print(f"Wrote {out} ({len(html.encode()) / 1e6:.2f} MB): {', '.join(names)} and the reference")
    if args.screenshot:
        from nnsmc_pin.visualization.browser import screenshot

        png = screenshot(out, args.screenshot, virtual_time_ms=int(1000 * args.screenshot_time))
        print(f"Wrote {png}: headless Chromium at t = {args.screenshot_time:g} s of the animation")
    return 0
