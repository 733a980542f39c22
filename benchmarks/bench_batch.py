"""Throughput of the batched simulator on paper-sim, against the scalar path in the same process.

Run: python benchmarks/bench_batch.py [--runs 200] [--duration 10] [--controller nnsmc]

Times ``--runs`` runs of ``--duration`` seconds of paper-sim (continuous mode, Dormand-Prince
5(4), dt = 1 ms) with per-run gains, and extrapolates linearly to 1000 runs of 40 s. The default
window of 10 s holds one of paper-sim's four passes through the vertical pose (t = 0, 10, 20,
30 s), where the adaptive integrator takes short steps, so its cost per simulated second is that of
the 40 s run up to the payload step. Logging is every 10 ms (the dynamics do not depend on it; a
1 ms log of 1000 x 40 s runs would take 3 GB per signal).

Printed: wall time, runs/s, the cost per run and control step, the integrator work, the scaling
from 1 to 2 threads of ``abaInParallel`` / ``rneaInParallel``, and every figure as a ratio to the
scalar ``simulate()`` of the same runs (a few of them, timed in this process) and to the bare
Pinocchio floor (the batched ``aba`` + ``rnea`` calls alone for the same number of stage
evaluations).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import pinocchio as pin

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.simulation.batch import simulate_batch
from nnsmc_pin.simulation.simulator import simulate

TARGET_RUNS, TARGET_DURATION = 1000, 40.0
RNEA_PER_STAGE = {"pd": 0, "pdg": 1, "smc": 2, "nnsmc": 2}


def controllers(name: str, robot, dt: float, runs: int, seed: int = 0):
    """Runs that differ in their gains: each scaled by a factor in [0.8, 1.2]."""
    rng = np.random.default_rng(seed)
    base = make_controller(name, robot, dt)
    key, nominal = {
        "pd": ("kp", getattr(base, "kp", None)),
        "pdg": ("kp", getattr(base, "kp", None)),
        "smc": ("robust_gain", getattr(base, "robust_gain", None)),
        "nnsmc": ("k1", getattr(getattr(base, "initial_weights", None), "k1", None)),
    }[name]
    return [
        make_controller(name, robot, dt, **{key: nominal * rng.uniform(0.8, 1.2)}) for _ in range(runs)
    ]


def floor_per_state(robot, batch: int, threads: int) -> float:
    """Bare Pinocchio cost [s] of one ``aba`` + one ``rnea`` per state of a batch."""
    pool = pin.ModelPool(robot.model, threads)
    rng = np.random.default_rng(1)
    q, v, tau = (rng.uniform(0.2, 1.0, (robot.nv, batch)) for _ in range(3))
    best = {}
    for name, fn in (("aba", pin.abaInParallel), ("rnea", pin.rneaInParallel)):
        times = []
        for _ in range(5):
            start = time.perf_counter()
            for _ in range(50):
                fn(threads, pool, q, v, tau)
            times.append((time.perf_counter() - start) / 50 / batch)
        best[name] = min(times)
    return best["aba"], best["rnea"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--duration", type=float, default=10.0, help="[s] per run")
    parser.add_argument("--controller", default="nnsmc", choices=sorted(RNEA_PER_STAGE))
    parser.add_argument("--scalar-runs", type=int, default=2, help="runs timed with simulate()")
    args = parser.parse_args()

    robot = load_robot()
    scenario = dataclasses.replace(load_scenario("paper-sim"), duration=args.duration)
    steps = round(args.duration / scenario.dt)
    print(
        f"paper-sim, {args.controller}, {args.runs} runs x {args.duration:g} s "
        f"({steps} control steps each), extrapolated to {TARGET_RUNS} x {TARGET_DURATION:g} s\n"
    )

    start = time.perf_counter()
    for controller in controllers(args.controller, robot, scenario.dt, args.scalar_runs):
        simulate(scenario, controller, log_period=0.01)
    scalar = (time.perf_counter() - start) / args.scalar_runs  # [s] per run
    print(f"scalar simulate(): {scalar:.3f} s per run = {1e6 * scalar / steps:.2f} us per step")

    wall = {}
    for threads in (1, 2):
        runs = controllers(args.controller, robot, scenario.dt, args.runs)
        start = time.perf_counter()
        out = simulate_batch(scenario, runs, log_period=0.01, num_threads=threads)
        wall[threads] = time.perf_counter() - start
        assert not out.diverged.any(), [e for e in out.errors if e is not None][:1]
        evaluations = 6 * (out.accepted + out.rejected)
        per_run = wall[threads] / args.runs
        step_us = 1e6 * per_run / steps
        target = per_run * TARGET_RUNS * TARGET_DURATION / args.duration
        aba, rnea = floor_per_state(robot, args.runs, threads)
        floor = float(np.mean(evaluations)) * (aba + RNEA_PER_STAGE[args.controller] * rnea)
        print(
            f"\nbatched, {threads} thread(s): {wall[threads]:.2f} s wall, "
            f"{args.runs / wall[threads]:.1f} runs/s, {step_us:.2f} us per run-step "
            f"({scalar / per_run:.1f}x faster than scalar)\n"
            f"  integrator: {np.mean(out.accepted) / steps:.2f} accepted and "
            f"{np.mean(out.rejected) / steps:.3f} rejected steps per control period (mean over "
            f"runs), {np.mean(evaluations) / steps:.1f} stage evaluations per period\n"
            f"  Pinocchio floor (aba {1e6 * aba:.2f} + {RNEA_PER_STAGE[args.controller]} x rnea "
            f"{1e6 * rnea:.2f} us/state per evaluation): {floor / per_run:.0%} of the batched "
            f"time\n"
            f"  extrapolated {TARGET_RUNS} x {TARGET_DURATION:g} s: {target:.0f} s "
            f"({target / 120.0:.2f}x the 120 s target); scalar on 2 processes: "
            f"{scalar * TARGET_RUNS * TARGET_DURATION / args.duration / 2:.0f} s"
        )
    print(f"\nthread scaling 1 -> 2: {wall[1] / wall[2]:.2f}x")


if __name__ == "__main__":
    main()
