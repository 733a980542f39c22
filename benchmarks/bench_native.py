"""Speed of the native engine, as ratios measured in this process (issue 16's targets).

Run on an idle machine:  python benchmarks/bench_native.py [--quick]

Every native figure is taken with the generated dynamics (the default) and, beside it, with
Pinocchio's generic algorithms (``dynamics="pinocchio"``).

Figures:
1. A 40 s paper-sim NNSMC run: Python engine / native engine (target >= 100x), and native / the
   C++ floor, i.e. the computed torque (two ``rnea``) and the forward dynamics (``aba``) per
   right-hand-side evaluation for the run's own evaluation count with nothing else, by the same
   dynamics; with the default Dormand-Prince 5(4) and with ROS2 (``[integrator] method = "ros2"``).
2. The simulation part of ``nnsmc-pin compare`` (pd, pdg, smc, nnsmc x 40 s paper-sim) as one
   native batch on 2 threads (target <= 0.25 s), with either integrator.
3. ``sweep sweep-paper`` (288 runs of 5 s, all 8 controllers) on 2 worker processes, in runs/s
   (target >= 100).
4. 1000 runs x 40 s of paper-sim NNSMC with per-run learning rates (target <= 60 s) and 1000 x
   20 s of paper-exp (target <= 12 s), on 2 threads; ``--quick`` runs 64 and extrapolates.
5. Thread scaling of a native batch from 1 to 2 threads.
6. UR5 and Panda (ur5-sim, panda-sim if bundled, NNSMC): pinocchio / generated per run (reported).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace

import numpy as np

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.adaptation import default_learning_rates
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.plant.rosenbrock import Rosenbrock2
from nnsmc_pin.simulation import native
from nnsmc_pin.simulation.simulator import execute, execute_many
from nnsmc_pin.studies.experiment import controller_run
from nnsmc_pin.sweep import load_sweep_spec, run_sweep


def timed(function, *args, **kwargs):
    start = time.perf_counter()
    value = function(*args, **kwargs)
    return time.perf_counter() - start, value


def line(label: str, measured: str, target: str, met: bool) -> None:
    print(f"  {label:<58s} {measured:>16s}   target {target:<10s} {'met' if met else 'NOT met'}")


def with_integrator(spec, method: str):
    return replace(spec, integrator=Rosenbrock2()) if method == "ros2" else spec


def with_dynamics(spec, dynamics: str):
    return replace(spec, dynamics=dynamics)


def single_run(robot, method: str) -> None:
    scenario = load_scenario("paper-sim")
    times = {}
    for dynamics in ("generated", "pinocchio"):
        spec = with_dynamics(with_integrator(controller_run(scenario, "nnsmc", robot), method), dynamics)
        execute(spec, "native")  # warm: the library is loaded, the caches are hot
        spec = with_dynamics(with_integrator(controller_run(scenario, "nnsmc", robot), method), dynamics)
        native_time, _ = timed(execute, spec, "native")
        stats = spec.integrator.stats
        # The kernel evaluates the closed loop once per restart (torque, plant) besides the
        # integrator's stages; NNSMC restarts at every control instant.
        evaluations = stats.evaluations + stats.restarts
        floor_time, _ = timed(native.floor, robot, robot, evaluations, dynamics)
        times[dynamics] = (native_time, floor_time)
    spec = with_integrator(controller_run(scenario, "nnsmc", robot), method)
    python_time, _ = timed(execute, spec, "python")
    print(
        f"1. paper-sim NNSMC 40 s, {method}: {evaluations} evaluations ({stats.accepted} steps accepted)"
    )
    for dynamics, (native_time, floor_time) in times.items():
        print(
            f"   {dynamics}: native {native_time:.3f} s, floor {floor_time:.3f} s "
            f"({1e6 * floor_time / evaluations:.3f} us per evaluation); python {python_time:.2f} s"
        )
    generated, pinocchio = times["generated"], times["pinocchio"]
    speedup = python_time / generated[0]
    line("python / native (generated)", f"{speedup:.1f}x", ">= 100x", speedup >= 100)
    line("python / native (pinocchio)", f"{python_time / pinocchio[0]:.1f}x", "(report)", True)
    line("native pinocchio / generated", f"{pinocchio[0] / generated[0]:.2f}x", "(report)", True)
    line("native / floor (generated)", f"{generated[0] / generated[1]:.2f}x", "(report)", True)


def comparison(robot, method: str) -> None:
    scenario = load_scenario("paper-sim")
    specs = [
        with_integrator(controller_run(scenario, name, robot), method)
        for name in ("pd", "pdg", "smc", "nnsmc")
    ]
    seconds, _ = timed(execute_many, specs, "native", 2)
    pinocchio_specs = [
        with_dynamics(with_integrator(controller_run(scenario, name, robot), method), "pinocchio")
        for name in ("pd", "pdg", "smc", "nnsmc")
    ]
    baseline, _ = timed(execute_many, pinocchio_specs, "native", 2)
    print(f"2. compare simulation (pd, pdg, smc, nnsmc x 40 s paper-sim, 2 threads), {method}")
    line("wall time (generated)", f"{seconds:.3f} s", "<= 0.25 s", seconds <= 0.25)
    line("pinocchio / generated", f"{baseline / seconds:.2f}x", "(report)", True)


def sweep() -> None:
    spec = load_sweep_spec("sweep-paper")
    with tempfile.TemporaryDirectory() as out:
        outcome = run_sweep(spec, out, workers=2)
    rate = outcome.runs_per_second
    print(f"3. sweep-paper: {outcome.executed} runs of {spec.duration:g} s, {outcome.elapsed:.1f} s")
    line("runs per second, 2 workers", f"{rate:.0f}", ">= 100", rate >= 100)


def nnsmc_runs(robot, scenario_name: str, count: int, method: str, seed: int = 0) -> list:
    scenario = load_scenario(scenario_name)
    rng = np.random.default_rng(seed)
    specs = []
    for _ in range(count):
        rates = default_learning_rates(scenario.dt, robot.nv) * rng.uniform(0.5, 2.0, (5, 1))
        spec = controller_run(scenario, "nnsmc", robot)
        controller = NeuralSlidingModeController(
            robot, scenario.dt, learning_rates=rates, **_table_gains(scenario)
        )
        specs.append(with_integrator(replace(spec, controller=controller), method))
    return specs


def _table_gains(scenario) -> dict:
    from nnsmc_pin.studies.experiment import controller_options

    options = controller_options(scenario, "nnsmc")
    options.pop("learning_rates", None)
    return options


def many_runs(robot, quick: bool) -> None:
    count = 64 if quick else 1000
    cases = (("paper-sim", "dp45", 60.0), ("paper-sim", "ros2", 60.0), ("paper-exp", "rk4", 12.0))
    for scenario_name, method, target in cases:
        seconds, failed = 0.0, 0
        for first in range(0, count, 64):  # in chunks, so that the logs of 1000 runs never coexist
            specs = nnsmc_runs(robot, scenario_name, min(64, count - first), method, seed=first)
            elapsed, outcomes = timed(execute_many, specs, "native", 2)
            seconds += elapsed
            failed += sum(not hasattr(outcome, "q") for outcome in outcomes)
        total = seconds * 1000 / count
        duration = load_scenario(scenario_name).duration
        print(
            f"4. {count} x {duration:g} s of {scenario_name} NNSMC (per-run rates), {method}, "
            f"2 threads: {seconds:.1f} s ({failed} diverged)"
        )
        label = f"1000 runs{' (extrapolated)' if quick else ''}"
        line(label, f"{total:.0f} s", f"<= {target:g} s", total <= target)


def scaling(robot) -> None:
    specs = nnsmc_runs(robot, "paper-exp", 8, "rk4")
    one, _ = timed(execute_many, specs, "native", 1)
    specs = nnsmc_runs(robot, "paper-exp", 8, "rk4")
    two, _ = timed(execute_many, specs, "native", 2)
    print(f"5. thread scaling, 8 x 20 s paper-exp NNSMC: 1 thread {one:.2f} s, 2 threads {two:.2f} s")
    line("speed-up 1 -> 2 threads", f"{one / two:.2f}x", "(report)", True)


def other_robots() -> None:
    from nnsmc_pin.scenario.scenario import bundled_scenarios

    for name in ("ur5-sim", "panda-sim"):
        if name not in bundled_scenarios():
            continue
        scenario = load_scenario(name)
        robot = load_robot(scenario.robot)
        times = {}
        for dynamics in ("generated", "pinocchio"):
            execute(with_dynamics(controller_run(scenario, "nnsmc", robot, 1.0), dynamics), "native")
            spec = with_dynamics(controller_run(scenario, "nnsmc", robot), dynamics)
            times[dynamics], _ = timed(execute, spec, "native")
        print(
            f"6. {name} NNSMC {scenario.duration:g} s: generated {times['generated']:.3f} s, "
            f"pinocchio {times['pinocchio']:.3f} s"
        )
        ratio = times["pinocchio"] / times["generated"]
        line("pinocchio / generated", f"{ratio:.2f}x", "(report)", True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="64 runs instead of 1000 in figure 4")
    args = parser.parse_args()
    robot = load_robot()
    for method in ("dp45", "ros2"):
        single_run(robot, method)
    for method in ("dp45", "ros2"):
        comparison(robot, method)
    sweep()
    many_runs(robot, args.quick)
    scaling(robot)
    other_robots()


if __name__ == "__main__":
    main()
