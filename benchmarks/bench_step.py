"""Cost of one closed-loop step of the Python engine, as a ratio to the bare Pinocchio calls.

Run: python benchmarks/bench_step.py   (the native engine: benchmarks/bench_native.py)

The baseline ("floor") is measured in the same process: one crba + computeCoriolisMatrix +
computeGeneralizedGravity + aba on the 3-DOF model. Every figure is printed in microseconds and as a
multiple of that floor, so the ratios can be compared across machines.

Then the continuous mode's work, which no clock sets: the closed-loop evaluations per 1 ms control
period of a 40 s paper-sim run (the integrator's stages plus one per restart) for every controller,
with Dormand-Prince restarting at every control instant and only where the closed loop jumps
(``[integrator] restart``), and their ratio.
"""

from __future__ import annotations

import dataclasses
import time
import timeit

import numpy as np
import pinocchio as pin

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.registry import CONTROLLERS, PAPER_CONTROLLERS, make_controller
from nnsmc_pin.plant.dormand_prince import RESTARTS, DormandPrince45
from nnsmc_pin.simulation import native
from nnsmc_pin.simulation.resolved_run import build_plant
from nnsmc_pin.simulation.simulator import execute, simulate
from nnsmc_pin.studies.experiment import controller_run

REPEAT = 20000


def per_call_us(fn, number: int = REPEAT) -> float:
    best = min(timeit.repeat(fn, number=number, repeat=5))
    return 1e6 * best / number


def main() -> None:
    robot = load_robot()
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(0)
    q, v, tau = rng.uniform(0.3, 1.2, 3), rng.normal(size=3), rng.normal(size=3)
    bare = {
        "crba": per_call_us(lambda: pin.crba(model, data, q)),
        "coriolis": per_call_us(lambda: pin.computeCoriolisMatrix(model, data, q, v)),
        "gravity": per_call_us(lambda: pin.computeGeneralizedGravity(model, data, q)),
        "aba": per_call_us(lambda: pin.aba(model, data, q, v, tau)),
    }
    floor = sum(bare.values())
    print("Bare Pinocchio calls [us]: " + ", ".join(f"{k} {x:.2f}" for k, x in bare.items()))
    print(f"Floor (their sum): {floor:.2f} us = 1.0x\n")

    scenario = load_scenario("paper-exp")  # sampled at 1 kHz: one controller call per step
    short = dataclasses.replace(scenario, duration=4.0)
    plant = build_plant(short, robot)
    ref = short.reference(0.5)
    print(f"{'controller':<10s} {'torque':>12s} {'update':>12s} {'closed-loop step':>20s}")
    for name in PAPER_CONTROLLERS:
        controller = make_controller(name, robot, short.dt)
        torque = per_call_us(lambda c=controller: c.torque(0.5, q, v, ref), 5000)
        t_tau = controller.torque(0.5, q, v, ref)
        update = per_call_us(lambda c=controller: c.update(0.5, q, v, ref, t_tau), 5000)
        controller.reset()
        steps = round(short.duration / short.dt)
        start = time.perf_counter()
        simulate(short, controller, plant=plant, engine="python")
        step = 1e6 * (time.perf_counter() - start) / steps
        print(
            f"{name:<10s} {torque:7.2f} us {torque / floor:3.1f}x {update:7.2f} us "
            f"{update / floor:3.1f}x {step:9.2f} us {step / floor:5.1f}x"
        )
    print("\nTarget: a full NNSMC closed-loop step <= 3x the floor.")
    evaluations_per_period(robot)


def evaluations_per_period(robot) -> None:
    """Closed-loop evaluations per control period on paper-sim, by DP45 restart rule."""
    engine = "native" if native.available() else "python"
    scenario = load_scenario("paper-sim")
    duration = scenario.duration if engine == "native" else 2.0
    print(
        f"\nEvaluations per 1 ms period, {duration:g} s paper-sim, DP45 ({engine} engine; "
        "stages + one per restart)"
    )
    print(f"{'controller':<15s} {'jumps':>5s} " + " ".join(f"{r:>13s}" for r in RESTARTS) + "  ratio")
    for name in CONTROLLERS:
        counts = []
        for restart in RESTARTS:
            spec = controller_run(scenario, name, robot, duration=duration)
            spec = dataclasses.replace(spec, integrator=DormandPrince45(restart=restart))
            execute(spec, engine)
            stats = spec.integrator.stats
            counts.append((stats.evaluations + stats.restarts) / spec.timing.steps)
        jumps = "yes" if spec.controller.torque_jumps else "no"
        print(
            f"{name:<15s} {jumps:>5s} "
            + " ".join(f"{count:13.3f}" for count in counts)
            + f"  {counts[0] / counts[1]:5.2f}x"
        )


if __name__ == "__main__":
    main()
