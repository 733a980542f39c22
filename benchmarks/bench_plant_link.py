"""What a period costs over the plant link: frame round trips, and lockstep runs against the simulator.

Run:  python benchmarks/bench_plant_link.py [--periods 20000]

1. Round trip per transport: a sensor frame out, a command frame back, through the Python face
   (frames encoded with :mod:`nnsmc_pin.realtime.frames`), p50 / p99 / p99.9 / max in us. Over shared
   memory and UDP the far end echoes in another process; in-process, in a thread of this one, so that
   the two ends share the GIL and its 5 ms switch interval shows in the tail.
2. A lockstep run served by the kernel (``serve_plant``) with the kernel's ControllerStep driven
   from a Python loop on the other end, per transport, on paper-exp and paper-bench: wall time per
   period, beside ``simulate(..., mode="sampled", engine="native")`` of the same run (the ratio is the
   link's and the Python loop's cost), and whether the two are bit for bit equal.

The load average is printed first: the machine is shared, and figures move with it.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_plant_link import free_udp_ports, shm_name  # noqa: E402
from test_plant_server import assert_same_run, compiled_step, control, served  # noqa: E402

from nnsmc_pin.realtime import (  # noqa: E402
    CommandFrame,
    InProcessLink,
    SensorFlag,
    SensorFrame,
    controller_link,
    plant_link,
    plant_run,
)
from nnsmc_pin.scenario.scenario import load_scenario  # noqa: E402
from nnsmc_pin.simulation.simulator import execute  # noqa: E402
from nnsmc_pin.studies.experiment import controller_run  # noqa: E402


def ends(kind):
    if kind == "in-process":
        link = InProcessLink()
        return link.controller, link.plant
    address = shm_name() if kind == "shm" else free_udp_ports()
    plant = plant_link(address)
    return controller_link(address), plant


ECHO = """
import sys
from nnsmc_pin.realtime import CommandFrame, SensorFlag, controller_link
link = controller_link(sys.argv[1])
print("ready", flush=True)
while True:
    frame = link.read_sensor(1.0)
    if frame is None:
        continue
    if frame.flags & SensorFlag.END:
        break
    link.write_command(CommandFrame(frame.sequence, frame.q))
"""


def round_trips(kind: str, count: int) -> np.ndarray:
    if kind != "in-process":
        return round_trips_across(kind, count)
    controller, plant = ends(kind)
    stop = threading.Event()

    def echo():
        while not stop.is_set():
            frame = controller.read_sensor(0.1)
            if frame is not None:
                controller.write_command(CommandFrame(frame.sequence, frame.q))

    thread = threading.Thread(target=echo, daemon=True)
    thread.start()
    times = np.empty(count)
    zeros = np.zeros(3)
    for k in range(count):
        start = time.perf_counter_ns()
        plant.write_sensor(SensorFrame(k, 0.0, zeros, zeros, zeros, zeros))
        while (answer := plant.read_command(1.0)) is None or answer.sequence != k:
            pass
        times[k] = time.perf_counter_ns() - start
    stop.set()
    thread.join()
    return times / 1e3


def round_trips_across(kind: str, count: int) -> np.ndarray:
    """The far end in another process (no shared GIL)."""
    address = shm_name() if kind == "shm" else free_udp_ports()
    plant = plant_link(address)
    echo = subprocess.Popen([sys.executable, "-c", ECHO, address], stdout=subprocess.PIPE, text=True)
    assert echo.stdout is not None and echo.stdout.readline().strip() == "ready"
    times = np.empty(count)
    zeros = np.zeros(3)
    for k in range(-100, count):  # 100 to warm up
        start = time.perf_counter_ns()
        plant.write_sensor(SensorFrame(k + 100, 0.0, zeros, zeros, zeros, zeros))
        while (answer := plant.read_command(1.0)) is None or answer.sequence != k + 100:
            pass
        if k >= 0:
            times[k] = time.perf_counter_ns() - start
    plant.write_sensor(SensorFrame(0, 0.0, zeros, zeros, zeros, zeros, SensorFlag.END))
    echo.wait(30)
    return times / 1e3


def lockstep(kind: str, name: str, duration: float) -> tuple[float, float, bool]:
    scenario = load_scenario(name)
    start = time.perf_counter()
    reference = execute(controller_run(scenario, "nnsmc", duration=duration), "native")
    simulated = time.perf_counter() - start
    step = compiled_step(scenario, "nnsmc", duration)
    controller, plant = ends(kind)
    start = time.perf_counter()
    join = served(plant, plant_run(scenario, duration))
    control(controller, step)
    result = join()
    wall = time.perf_counter() - start
    try:
        assert_same_run(result.result, reference, name)
        equal = True
    except AssertionError:
        equal = False
    return simulated / reference.t.size, wall / reference.t.size, equal


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=20000, help="round trips per transport")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"\nround trip, Python on both ends [us]  ({args.periods} per transport)")
    for kind in ("in-process", "shm", "udp"):
        t = round_trips(kind, args.periods)
        p50, p99, p999 = np.percentile(t, [50, 99, 99.9])
        print(f"  {kind:10s} p50 {p50:7.1f}  p99 {p99:7.1f}  p99.9 {p999:8.1f}  max {t.max():9.1f}")
    print("\nlockstep, NNSMC (kernel step driven from Python) [us per period]")
    for name, duration in (("paper-exp", 5.0), ("paper-bench", 2.0)):
        for kind in ("in-process", "shm", "udp"):
            simulated, wall, equal = lockstep(kind, name, duration)
            print(
                f"  {name:11s} {kind:10s} served {1e6 * wall:7.1f}  simulated {1e6 * simulated:6.1f}  "
                f"ratio {wall / simulated:5.1f}  bit for bit: {equal}"
            )


if __name__ == "__main__":
    main()
