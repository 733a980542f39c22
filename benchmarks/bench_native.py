"""Speed of the native engine, as ratios measured in this process (issue 8's targets).

Run on an idle machine:  python benchmarks/bench_native.py [--quick]

Figures:
1. A 40 s paper-sim NNSMC run: Python engine / native engine (target >= 40x), and native / the
   C++ floor, i.e. two ``rnea`` and one ``aba`` per right-hand-side evaluation for the run's own
   evaluation count with nothing else (target <= 1.5x); with the default Dormand-Prince 5(4) and
   with ROS2 (``[integrator] method = "ros2"``).
2. The simulation part of ``nnsmc-pin compare`` (pd, pdg, smc, nnsmc x 40 s paper-sim) as one
   native batch on 2 threads (target < 0.5 s), with either integrator.
3. ``sweep sweep-paper`` (288 runs of 5 s, all 8 controllers) on 2 worker processes, in runs/s
   (target >= 100).
4. 1000 runs x 40 s of paper-sim NNSMC with per-run learning rates (target < 120 s) and 1000 x
   20 s of paper-exp (target < 40 s), on 2 threads; ``--quick`` runs 64 and extrapolates.
5. Thread scaling of a native batch from 1 to 2 threads.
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


def single_run(robot, method: str) -> None:
    scenario = load_scenario("paper-sim")
    spec = with_integrator(controller_run(scenario, "nnsmc", robot), method)
    native_time, _ = timed(execute, spec, "native")
    stats = spec.integrator.stats
    # The kernel evaluates the closed loop once per restart (torque, plant) besides the
    # integrator's stages; NNSMC restarts at every control instant.
    evaluations = stats.evaluations + stats.restarts
    floor_time, _ = timed(native.floor, robot, robot, evaluations)
    spec = with_integrator(controller_run(scenario, "nnsmc", robot), method)
    python_time, _ = timed(execute, spec, "python")
    print(
        f"1. paper-sim NNSMC 40 s, {method}: {evaluations} evaluations ({stats.accepted} steps accepted)"
    )
    print(
        f"   python {python_time:.2f} s, native {native_time:.3f} s, floor {floor_time:.3f} s "
        f"({1e6 * floor_time / evaluations:.2f} us per evaluation)"
    )
    speedup, overhead = python_time / native_time, native_time / floor_time
    line("python / native", f"{speedup:.1f}x", ">= 40x", speedup >= 40)
    line("native / floor", f"{overhead:.2f}x", "<= 1.5x", overhead <= 1.5)


def comparison(robot, method: str) -> None:
    scenario = load_scenario("paper-sim")
    specs = [
        with_integrator(controller_run(scenario, name, robot), method)
        for name in ("pd", "pdg", "smc", "nnsmc")
    ]
    seconds, _ = timed(execute_many, specs, "native", 2)
    print(f"2. compare simulation (pd, pdg, smc, nnsmc x 40 s paper-sim, 2 threads), {method}")
    line("wall time", f"{seconds:.2f} s", "< 0.5 s", seconds < 0.5)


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
    cases = (("paper-sim", "dp45", 120.0), ("paper-sim", "ros2", 120.0), ("paper-exp", "rk4", 40.0))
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
        line(label, f"{total:.0f} s", f"< {target:g} s", total < target)


def scaling(robot) -> None:
    specs = nnsmc_runs(robot, "paper-exp", 8, "rk4")
    one, _ = timed(execute_many, specs, "native", 1)
    specs = nnsmc_runs(robot, "paper-exp", 8, "rk4")
    two, _ = timed(execute_many, specs, "native", 2)
    print(f"5. thread scaling, 8 x 20 s paper-exp NNSMC: 1 thread {one:.2f} s, 2 threads {two:.2f} s")
    line("speed-up 1 -> 2 threads", f"{one / two:.2f}x", "(report)", True)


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


if __name__ == "__main__":
    main()
