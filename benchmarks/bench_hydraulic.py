"""Speed of the hydraulic bench (issue 10), as ratios measured in this process.

Run on an idle machine:  python benchmarks/bench_hydraulic.py [--quick]

Figures:
1. paper-bench SMC and NNSMC: the Python engine against the kernel, per simulated second (the
   Python run is 2 s, or 0.5 s with ``--quick``; the kernel's is the whole 20 s).
2. The price of the hydraulics in the kernel: a 20 s paper-bench run against the same controller
   on paper-exp's ideal torque sources (the same 1 kHz loop, reference and encoders).
3. ``sweep sweep-bench`` (81 runs of 20 s) on 2 worker processes, in runs/s.
"""

from __future__ import annotations

import argparse
import tempfile

from bench_native import timed  # benchmarks/ is the script's folder, first on sys.path

from nnsmc_pin import load_scenario
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.experiment import controller_run
from nnsmc_pin.sweep import load_sweep_spec, run_sweep


def engines(python_duration: float) -> None:
    bench = load_scenario("paper-bench")
    print("1. paper-bench, Python engine / kernel, per simulated second")
    for name in ("smc", "nnsmc"):
        spec = controller_run(bench, name)
        native_time, _ = timed(execute, spec, "native")
        python_time, _ = timed(execute, controller_run(bench, name, duration=python_duration), "python")
        ratio = (python_time / python_duration) / (native_time / bench.duration)
        print(
            f"   {name:>6s}: kernel {native_time:.3f} s for {bench.duration:g} s, Python "
            f"{python_time:.2f} s for {python_duration:g} s: {ratio:.0f}x"
        )


def price_of_hydraulics() -> None:
    bench, source = load_scenario("paper-bench"), load_scenario("paper-exp")
    print("2. kernel, paper-bench / paper-exp (hydraulics against torque sources), 20 s runs")
    for name in ("smc", "nnsmc"):
        hydraulic = controller_run(bench, name)
        hydraulic_time, _ = timed(execute, hydraulic, "native")
        torque_time, _ = timed(execute, controller_run(source, name), "native")
        print(
            f"   {name:>6s}: {hydraulic_time:.3f} s against {torque_time:.3f} s: "
            f"{hydraulic_time / torque_time:.1f}x"
        )


def sweep() -> None:
    spec = load_sweep_spec("sweep-bench")
    with tempfile.TemporaryDirectory() as out:
        outcome = run_sweep(spec, out, workers=2)
    print(
        f"3. sweep-bench: {outcome.executed} runs of {spec.duration:g} s in {outcome.elapsed:.1f} s, "
        f"{outcome.runs_per_second:.1f} runs/s on 2 workers"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a 0.5 s Python run instead of 2 s")
    arguments = parser.parse_args()
    engines(0.5 if arguments.quick else 2.0)
    price_of_hydraulics()
    sweep()


if __name__ == "__main__":
    main()
