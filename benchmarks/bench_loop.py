"""A free-running loop at 1 kHz against the plant server, with and without garbage beside it.

Run: python benchmarks/bench_loop.py [--duration 60] [--rounds 1] [--cpu -1]
                                     [--transport shm|udp] [--law nnsmc]
     python benchmarks/bench_loop.py --soak 600    (the logger: 10 minutes at 1 kHz, 0 dropped rows)

The plant server (paper-exp's plant, real time, watchdog 20 periods) and the loop runner (the law's
compiled step, real time, with its log) run in this process, each in its own kernel thread with the
GIL released. The runs alternate: alone, then with a Python thread churning garbage beside it
(lists and dicts made and dropped in a loop, the collector running), ``--rounds`` times each, so
that a drift of the machine (its load, its clock frequency) falls on both conditions alike. The
loop's figures are printed for every run, and the step's compute p99 (the one the issue bounds,
< 1 us of change) as the median over the rounds of each condition, with the spread of the paired
differences. ``--cpu N`` pins the loop's thread to CPU N and the plant server's to the other one:
unpinned, the scheduler moves the loop between cores and the step pays a cold cache each time.
Every late frame and deadline miss is counted by the loop itself. The machine's load is printed:
figures compare only at a similar load. With --soak the run is one long run with its log,
checked to have dropped 0 rows and read back by SimulationResult.load_npz; its watchdogs are off (it
measures the logger, and a stall of the machine must not end it early), its late frames counted.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
from dataclasses import replace
from pathlib import Path

import numpy as np

from nnsmc_pin.realtime import CompiledStep, scenario_step
from nnsmc_pin.realtime.compiled_step import step_spec
from nnsmc_pin.realtime.loop_log import read_loop_log
from nnsmc_pin.realtime.loop_runner import LoopReport, LoopSpec, run_loop
from nnsmc_pin.realtime.plant_link import controller_link, plant_link
from nnsmc_pin.realtime.plant_server import ServeMode, plant_run, serve_plant
from nnsmc_pin.realtime.realtime_session import RealtimeRequest
from nnsmc_pin.scenario import load_scenario
from nnsmc_pin.simulation.result import SimulationResult


def churn(stop: threading.Event) -> None:
    """Make and drop garbage until ``stop``: cycles the collector must find."""
    while not stop.is_set():
        junk = [{"a": [i, str(i)], "b": (i, i + 1.0)} for i in range(2000)]
        for a, b in zip(junk, junk[1:]):
            a["next"] = b  # reference cycles
        del junk


def one_run(
    law: str,
    address: str,
    duration: float,
    log: Path | None,
    garbage: bool,
    lenient: bool = False,
    cpu: int = -1,
) -> LoopReport:
    scenario = replace(load_scenario("paper-exp"), dynamics="generated")
    served = plant_run(scenario, duration=duration + 1.0)
    plant = plant_link(address)
    box: dict = {}
    server = threading.Thread(
        target=lambda: box.update(
            out=serve_plant(
                served,
                plant,
                ServeMode.REAL_TIME,
                command_timeout=5.0,
                watchdog_periods=10**9 if lenient else 20,
                realtime=RealtimeRequest(cpu=-1 if cpu < 0 else 1 - cpu % 2),
            )
        ),
        daemon=True,
    )
    server.start()
    parts = scenario_step(scenario, law)
    step = CompiledStep(step_spec(parts.controller, parts.reference, parts.limits, dynamics="generated"))
    periods = int(round(duration / scenario.dt))
    watchdog = {"missed_frames": 10**9, "max_sequence_gap": 10**9} if lenient else {}
    spec = LoopSpec(
        period=scenario.dt,
        periods=periods,
        log=str(log) if log else "",
        log_capacity=1 << 15,
        realtime=RealtimeRequest(cpu=cpu),
        **watchdog,
    )
    stop = threading.Event()
    churner = threading.Thread(target=churn, args=(stop,), daemon=True)
    if garbage:
        churner.start()
    try:
        report = run_loop(step, controller_link(address), spec)
    finally:
        stop.set()
    server.join(10.0)
    return report


def main() -> None:
    """Run the benchmark; with --soak, exit 1 unless the log is whole (0 dropped, every row read)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=60.0, help="seconds per run (default 60)")
    parser.add_argument("--transport", choices=("shm", "udp"), default="shm")
    parser.add_argument("--law", default="nnsmc")
    parser.add_argument("--rounds", type=int, default=1, help="alone/garbage pairs (default 1)")
    parser.add_argument("--cpu", type=int, default=-1, help="pin the loop to this CPU (0 or 1)")
    parser.add_argument("--soak", type=float, default=0.0, help="one logged run of this many seconds")
    args = parser.parse_args()
    address = "shm:nnsmc-bench-loop" if args.transport == "shm" else "udp:47400"
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; {os.cpu_count()} CPUs")
    if args.soak:
        with tempfile.TemporaryDirectory() as folder:
            log = Path(folder) / "soak.log"
            report = one_run(args.law, address, args.soak, log, garbage=False, lenient=True)
            print("\n".join(report.lines()))
            result = read_loop_log(log, args.law, "paper-exp")
            back = SimulationResult.load_npz(result.save_npz(Path(folder) / "soak.npz"))
            print(
                f"soak: {report.log.written} rows published, {report.log.dropped} dropped, "
                f"{len(back.t)} read back by load_npz"
            )
            whole = report.log.dropped == 0 and len(back.t) == report.log.written
        sys.exit(0 if whole else 1)
    p99: dict[str, list[float]] = {"alone": [], "with garbage": []}
    for round_ in range(1, args.rounds + 1):
        for garbage in (False, True):
            name = "with garbage" if garbage else "alone"
            report = one_run(args.law, address, args.duration, None, garbage, cpu=args.cpu)
            p99[name].append(report.compute.p99)
            print(f"--- round {round_}: {args.law} over {args.transport}, {args.duration:.0f} s, {name}")
            print("\n".join(report.lines()))
    alone, busy = np.median(p99["alone"]), np.median(p99["with garbage"])
    change = 1e6 * (np.array(p99["with garbage"]) - np.array(p99["alone"]))
    print(
        f"step compute p99, median of {args.rounds}: {1e6 * alone:.2f} us alone, "
        f"{1e6 * busy:.2f} us with garbage: {1e6 * (busy - alone):+.2f} us "
        f"(paired differences {change.min():+.2f} .. {change.max():+.2f} us)"
    )
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
