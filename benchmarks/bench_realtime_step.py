"""Cost of one real-time controller step, per law and rigid-body terms, from Python.

Run: python benchmarks/bench_realtime_step.py [steps]   (default 100000 per law)

Each law is built as ``nnsmc-pin simulate`` builds it on paper-exp (its nominal model, its gains,
the scenario's drives as limits, URDF-like guards) and stepped ``steps`` times on the reference's
states plus a tracking error, after 2,000 steps of warm-up. Every call is timed alone
(``time.perf_counter_ns`` before and after), so the figures hold the binding and the timer. Their
overhead is measured the same way on a step latched in TIME_JUMP with the zero safe command, whose
C++ work is a flag test and three stores: the "net" column is a law's percentile less that
overhead's median, the compiled step's own cost. The Python twin's step is timed on fewer steps.
The machine's load is printed: figures compare only at a similar load.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.realtime import (
    CompiledStep,
    ControllerStep,
    InputGuards,
    SafeCommand,
    scenario_step,
    step_spec,
)

GUARDS = InputGuards(position_min=-3.0, position_max=3.0, velocity_limit=20.0)
DT = 1e-3
WARM_UP = 2000


def frames(reference, count: int = 1000) -> list[tuple[np.ndarray, np.ndarray]]:
    """States near the reference over ``count`` periods, cycled through by the loops."""
    rows = []
    for k in range(count):
        ref = reference(k * DT)
        rows.append((ref.q + 0.01 * np.sin(k * DT + np.arange(3.0)), ref.v.copy()))
    return rows


def timed(step, rows, steps: int, start: int = 0) -> np.ndarray:
    """Nanoseconds of each of ``steps`` calls of ``step(t, q, v, out)``."""
    out = np.zeros(3)
    clock = time.perf_counter_ns
    samples = np.empty(steps, dtype=np.int64)
    count = len(rows)
    for i in range(steps):
        k = start + i
        q, v = rows[k % count]
        t = k * DT
        begin = clock()
        step(t, q, v, out)
        samples[i] = clock() - begin
    return samples


def percentiles(samples: np.ndarray) -> tuple[float, ...]:
    """p50, p99, p99.9 and max [us]."""
    p50, p99, p999 = np.percentile(samples, [50, 99, 99.9])
    return p50 / 1e3, p99 / 1e3, p999 / 1e3, samples.max() / 1e3


def overhead(steps: int) -> tuple[float, ...]:
    """The binding's and the timer's cost per call: a latched step with the zero safe command."""
    parts = scenario_step("paper-exp", "pd")
    step = CompiledStep(
        step_spec(parts.controller, parts.reference, safe=SafeCommand.ZERO, dynamics="pinocchio")
    )
    out = np.zeros(3)
    q, v = frames(parts.reference, 1)[0]
    step.step(0.0, q, v, out)
    step.step(-1.0, q, v, out)  # back in time: latched from here on
    assert step.latched
    return percentiles(timed(step.step, frames(parts.reference), steps, start=10))


def main() -> None:
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    load = os.getloadavg()[0]
    print(f"load average at start: {load:.2f} on {os.cpu_count()} cores; {steps} steps per law")
    bare = overhead(steps)
    print(
        f"binding + timer overhead per call (latched step): p50 {bare[0]:.3f} us, p99 {bare[1]:.3f}, "
        f"p99.9 {bare[2]:.3f}, max {bare[3]:.1f}"
    )
    header = f"{'terms':9} {'law':14} {'p50':>7} {'p99':>7} {'p99.9':>7} {'max':>7}"
    print(f"{header}   net p50  net p99 [us] (net: less the overhead's p50)")
    for dynamics in ("generated", "pinocchio"):
        for name in CONTROLLERS:
            parts = scenario_step("paper-exp", name)
            step = CompiledStep(
                step_spec(parts.controller, parts.reference, parts.limits, GUARDS, dynamics=dynamics)
            )
            rows = frames(parts.reference)
            timed(step.step, rows, WARM_UP)
            p50, p99, p999, worst = percentiles(timed(step.step, rows, steps, start=WARM_UP))
            print(
                f"{dynamics:9} {name:14} {p50:7.3f} {p99:7.3f} {p999:7.3f} {worst:7.1f}   "
                f"{p50 - bare[0]:7.3f}  {p99 - bare[0]:7.3f}",
                flush=True,
            )
    print("the Python twin (ControllerStep over the Python law), 2,000 steps:")
    for name in CONTROLLERS:
        parts = scenario_step("paper-exp", name)
        twin = ControllerStep(parts.controller, parts.reference, parts.limits, GUARDS)
        p50, p99, p999, worst = percentiles(timed(twin.step, frames(parts.reference), 2000))
        print(f"python    {name:14} {p50:7.1f} {p99:7.1f} {p999:7.1f} {worst:7.1f}")
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
