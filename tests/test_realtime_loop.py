"""The loop runner against plants over links: lockstep equal to the simulator, faults that end safe.

The controller is the compiled step of a registered law (``nnsmc_pin.realtime``), run by the kernel's
loop (``run_loop``); the plant is the kernel's plant server (``serve_plant``) in a thread, or a driver
written here that speaks the frame format (``nnsmc_pin.realtime.frames``) to inject faults.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace

import numpy as np
import pytest

from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.exceptions import LinkError
from nnsmc_pin.realtime import CompiledStep, StepStatus, scenario_step
from nnsmc_pin.realtime.compiled_step import step_spec
from nnsmc_pin.realtime.frames import CommandFlag, SensorFlag, SensorFrame
from nnsmc_pin.realtime.loop_log import read_loop_log, read_loop_rows
from nnsmc_pin.realtime.loop_runner import LoopEnd, LoopSpec, run_loop
from nnsmc_pin.realtime.plant_link import InProcessLink, controller_link, plant_link
from nnsmc_pin.realtime.plant_server import ServeMode, plant_run, serve_plant
from nnsmc_pin.realtime.realtime_session import QUIET as NO_REQUESTS
from nnsmc_pin.scenario import load_scenario
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import simulate

NAMES = list(CONTROLLERS)
QUIET = {"realtime": NO_REQUESTS}  # no real-time requests in the tests


def _scenario(name: str):
    return replace(load_scenario(name), dynamics="pinocchio")


def _step(scenario, name: str) -> tuple[CompiledStep, object]:
    parts = scenario_step(scenario, name)
    return CompiledStep(
        step_spec(parts.controller, parts.reference, parts.limits, dynamics="pinocchio")
    ), parts


def _served(scenario, address: str, periods: int, **options):
    """The plant server of ``scenario`` on ``address`` in a thread; its result in box["out"]."""
    spec = plant_run(scenario, duration=periods * scenario.dt)
    plant = plant_link(address)
    box: dict = {}
    thread = threading.Thread(
        target=lambda: box.update(out=serve_plant(spec, plant, **options)), daemon=True
    )
    thread.start()
    return thread, box


def _looping(step, link, spec):
    """``run_loop`` of ``step`` on the controller end ``link`` in a thread; box["report"] its report."""
    box: dict = {}
    thread = threading.Thread(target=lambda: box.update(report=run_loop(step, link, spec)), daemon=True)
    thread.start()
    return thread, box


@pytest.mark.parametrize("scenario_name, periods", [("paper-exp", 300), ("paper-bench", 200)])
@pytest.mark.parametrize("transport", ["shm", "udp"])
@pytest.mark.parametrize("name", NAMES)
def test_lockstep_over_a_link_equals_the_sampled_native_run(
    tmp_path, scenario_name, periods, transport, name
):
    scenario = _scenario(scenario_name)
    address = f"shm:nnsmc-test-{name}" if transport == "shm" else f"udp:{47100 + 2 * NAMES.index(name)}"
    thread, box = _served(scenario, address, periods, mode=ServeMode.LOCKSTEP, command_timeout=20.0)
    step, parts = _step(scenario, name)
    spec = LoopSpec(period=scenario.dt, lockstep=True, log=str(tmp_path / "loop.log"), **QUIET)
    report = run_loop(step, controller_link(address), spec)
    thread.join(30.0)
    assert report.end is LoopEnd.PLANT_ENDED, report.lines()
    assert report.frames == periods and report.faulted_steps == 0 and report.late_frames == 0
    served = box["out"].result
    ref = simulate(
        scenario,
        scenario_step(scenario, name).controller,
        mode="sampled",
        engine="native",
        duration=periods * scenario.dt,
        dynamics="pinocchio",
    )
    loop = read_loop_log(
        tmp_path / "loop.log", name, scenario.name, tuple(parts.controller.adapted_gains())
    )
    where = f"{name} on {scenario_name} over {transport}"
    for name_ in ("q", "v", "tau"):
        np.testing.assert_array_equal(
            getattr(served, name_), getattr(ref, name_), err_msg=f"{where}: plant {name_}"
        )
    np.testing.assert_array_equal(loop.tau_cmd, ref.tau_cmd, err_msg=f"{where}: the law's torque")
    read = ref.q_measured if ref.q_measured is not None else ref.q
    np.testing.assert_array_equal(loop.q, read, err_msg=f"{where}: the q the controller read")
    for gain, values in ref.gains.items():
        np.testing.assert_array_equal(loop.gains[gain], values, err_msg=f"{where}: gain {gain}")


class Driver:
    """A plant written against the frame format: frames from a recorded run, faults injected."""

    def __init__(self, link, q, v, dt):
        self.link, self.q, self.v, self.dt = link, q, v, dt
        self.commands: list = []

    def send(self, k: int, q=None) -> None:
        q = self.q[k] if q is None else q
        zeros = np.zeros_like(q)
        self.link.write_sensor(SensorFrame(k, k * self.dt, q, self.v[k], zeros, zeros))

    def answer(self, timeout: float = 5.0):
        command = self.link.read_command(timeout)
        if command is not None:
            self.commands.append(command)
        return command


def _recorded(scenario, name: str, periods: int):
    return simulate(
        scenario,
        scenario_step(scenario, name).controller,
        mode="sampled",
        engine="native",
        duration=periods * scenario.dt,
        dynamics="pinocchio",
    )


@pytest.mark.parametrize("name", NAMES)
def test_a_nan_frame_ends_safe_in_its_own_period_and_leaves_the_law_untouched(tmp_path, name):
    scenario = _scenario("paper-exp")
    run = _recorded(scenario, name, 60)
    link = InProcessLink()
    step, _ = _step(scenario, name)
    spec = LoopSpec(
        period=scenario.dt, lockstep=True, safe_periods=5, log=str(tmp_path / "l.log"), **QUIET
    )
    thread, box = _looping(step, link.controller, spec)
    driver = Driver(
        link.plant, run.q_measured if run.q_measured is not None else run.q, run.v, scenario.dt
    )
    bad = 40
    for k in range(bad):
        driver.send(k)
        assert driver.answer() is not None, f"{name}: no answer to frame {k}"
    # The state after the last good frame, by a second step fed the same frames: the loop's own
    # step adapts after it answers, so reading it here would race that update.
    twin, _ = _step(scenario, name)
    out = np.zeros(twin.nv)
    for k in range(bad):
        twin.step(k * scenario.dt, driver.q[k], driver.v[k], out)
    before = twin.state()
    gains = twin.gains()
    q = driver.q[bad].copy()
    q[0] = np.nan
    driver.send(bad, q)
    safe = driver.answer()
    assert safe.sequence == bad and safe.flags & CommandFlag.SAFE, (
        f"{name}: the NaN frame's answer is SAFE"
    )
    assert safe.status == StepStatus.NON_FINITE_STATE
    assert np.all(np.isfinite(safe.tau)), f"{name}: the safe torque is finite"
    for k in range(bad + 1, bad + 8):  # the loop sends SAFE for safe_periods, then STOP
        driver.send(k)
        answer = driver.answer(1.0)
        assert answer is not None, f"{name}: no answer to frame {k}"
        if answer.flags & CommandFlag.STOP:
            break
    thread.join(10.0)
    report = box["report"]
    assert report.end is LoopEnd.SAFE_FAULT and report.first_safe_period == report.fault_period == bad
    assert report.nan_frames == 1 and report.faulted_steps == 1
    assert driver.commands[-1].flags & CommandFlag.STOP
    np.testing.assert_array_equal(step.gains(), gains, err_msg=f"{name}: the gains after the NaN frame")
    after = step.state()
    if before is not None:
        for field, value in vars(before).items():
            np.testing.assert_array_equal(getattr(after, field), value, err_msg=f"{name}: state {field}")
            assert np.all(np.isfinite(np.asarray(getattr(after, field), dtype=float))), (
                f"{name}: {field} finite"
            )
    log = read_loop_log(tmp_path / "l.log")
    np.testing.assert_array_equal(
        log.signals["sequence"][: bad + 1], np.arange(bad + 1), err_msg="every row logged"
    )


def test_twenty_missed_frames_end_safe_on_the_twentieth(tmp_path):
    scenario = _scenario("paper-exp")
    run = _recorded(scenario, "nnsmc", 30)
    link = InProcessLink()
    step, _ = _step(scenario, "nnsmc")
    spec = LoopSpec(
        period=scenario.dt,
        lockstep=True,
        frame_timeout=0.1,
        missed_frames=20,
        safe_periods=3,
        log=str(tmp_path / "m.log"),
        **QUIET,
    )
    thread, box = _looping(step, link.controller, spec)
    driver = Driver(link.plant, run.q, run.v, scenario.dt)
    for k in range(10):
        driver.send(k)
        driver.answer()
    first = driver.answer(
        10.0
    )  # the plant says nothing more: the loop misses 20 frames (2 s), then goes safe
    assert first is not None and first.flags & CommandFlag.SAFE and first.sequence == 9
    thread.join(10.0)
    report = box["report"]
    assert report.end is LoopEnd.SAFE_MISSED_FRAMES
    assert report.fault_period == 10 and report.first_safe_period == 10 + 19, report.lines()
    assert report.late_frames == 20 + 2
    log = read_loop_log(tmp_path / "m.log")
    assert len(log.t) == report.periods


def _cli(*args: str) -> subprocess.Popen:
    """``nnsmc-pin ARGS`` in its own process."""
    return subprocess.Popen(
        [sys.executable, "-m", "nnsmc_pin.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _gone(process: subprocess.Popen) -> bool:
    process.wait(10.0)
    try:
        os.kill(process.pid, 0)
    except ProcessLookupError:
        return True
    return False


def test_a_plant_killed_with_kill_9_ends_the_loop_safe_with_its_log_whole(tmp_path):
    address = "shm:nnsmc-test-kill-plant"
    plant = _cli(
        "serve-plant",
        "--scenario",
        "paper-exp",
        "--link",
        address,
        "--duration",
        "30",
        "--watchdog",
        "100000",
        "--out",
        str(tmp_path / "plant.npz"),
    )
    scenario = _scenario("paper-exp")
    step, _ = _step(scenario, "pd")
    spec = LoopSpec(
        period=scenario.dt,
        missed_frames=50,
        max_sequence_gap=10**6,  # a stall of the machine before the kill must not end the run
        safe_periods=5,
        first_frame_timeout=60.0,
        log=str(tmp_path / "loop.log"),
        **QUIET,
    )
    deadline = time.monotonic() + 60.0
    while True:  # the server's segment appears once it has loaded its scenario
        try:
            link = controller_link(address)
            break
        except LinkError:
            assert time.monotonic() < deadline, "the plant server did not start"
            time.sleep(0.1)
    thread, box = _looping(step, link, spec)
    time.sleep(1.5)
    plant.send_signal(signal.SIGKILL)
    thread.join(20.0)
    report = box["report"]
    assert _gone(plant) and plant.returncode == -signal.SIGKILL
    assert report.end is LoopEnd.SAFE_MISSED_FRAMES, report.lines()
    assert report.first_safe_period == report.fault_period + spec.missed_frames - 1, "safe when detected"
    assert report.periods == report.first_safe_period + spec.safe_periods
    index = read_loop_rows(tmp_path / "loop.log").column("index")
    np.testing.assert_array_equal(
        index, np.arange(report.periods), err_msg="every period's row, once, in order"
    )
    assert report.frames > 500, report.lines()
    plant_link(address)  # the dead server's segment is taken over


def test_a_controller_killed_with_kill_9_leaves_the_plant_safe_and_its_log_readable(tmp_path):
    address = "shm:nnsmc-test-kill-controller"
    scenario = _scenario("paper-exp")
    server, box = _served(scenario, address, 4000, mode=ServeMode.REAL_TIME, watchdog_periods=200)
    out = tmp_path / "loop.npz"
    controller = _cli(
        "run-loop",
        "--scenario",
        "paper-exp",
        "--controller",
        "nnsmc",
        "--link",
        address,
        "--priority",
        "0",
        "--no-lock-memory",
        "--dynamics",
        "pinocchio",
        "--missed-frames",
        "1000000",
        "--max-sequence-gap",
        "1000000",
        "--out",
        str(out),
    )
    log = tmp_path / "loop.npz.log"
    deadline = time.monotonic() + 60.0
    while not (log.is_file() and log.stat().st_size > 64 + 8 * 500 * 100):  # some 500 rows written
        assert time.monotonic() < deadline and controller.poll() is None, "the loop did not run"
        time.sleep(0.05)
    controller.send_signal(signal.SIGKILL)
    assert _gone(controller) and controller.returncode == -signal.SIGKILL
    server.join(30.0)
    result = box["out"]
    rows = read_loop_log(log)
    answered = int(rows.signals["sequence"][-1])
    assert result.watchdog_trips == 1 and answered < result.safe_since <= answered + 200 + 2, (
        f"the plant went safe at {result.safe_since}, the last command answered {answered}"
    )
    assert result.safe_periods == result.periods - result.safe_since
    index = read_loop_rows(log).column("index")
    np.testing.assert_array_equal(
        index, np.arange(len(index)), err_msg="the killed loop's rows, whole and in order"
    )
    assert len(index) > 400


@pytest.mark.parametrize("number", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_a_signal_ends_both_processes_cleanly_with_one_line(tmp_path, number):
    address = f"shm:nnsmc-test-{signal.Signals(number).name.lower()}"
    plant = _cli(
        "serve-plant",
        "--scenario",
        "paper-exp",
        "--link",
        address,
        "--duration",
        "30",
        "--lockstep",
        "--out",
        str(tmp_path / "plant.npz"),
    )
    deadline = time.monotonic() + 60.0
    while not os.path.exists(f"/dev/shm/{address[4:]}"):
        assert time.monotonic() < deadline and plant.poll() is None, "the plant server did not start"
        time.sleep(0.1)
    out = tmp_path / "loop.npz"
    controller = _cli(
        "run-loop",
        "--controller",
        "pd",
        "--link",
        address,
        "--lockstep",
        "--priority",
        "0",
        "--no-lock-memory",
        "--dynamics",
        "pinocchio",
        "--out",
        str(out),
    )
    log = tmp_path / "loop.npz.log"
    while not (log.is_file() and log.stat().st_size > 64 + 8 * 200 * 30):
        assert time.monotonic() < deadline and controller.poll() is None, "the loop did not run"
        time.sleep(0.05)
    controller.send_signal(number)
    said, _ = controller.communicate(timeout=20.0)
    lines = [line for line in said.splitlines() if "stopped by" in line]
    name = signal.Signals(number).name
    assert controller.returncode == 128 + number and len(lines) == 1 and name in lines[0], said
    plant_said, _ = plant.communicate(timeout=20.0)
    assert plant.returncode == 0 and "stopped" in plant_said.lower(), plant_said
    assert SimulationResult.load_npz(out).mode == "realtime"
    assert SimulationResult.load_npz(tmp_path / "plant.npz").q.shape[0] > 100


@pytest.mark.parametrize(
    "fault, end, status",
    [
        ("gap", LoopEnd.SAFE_SEQUENCE_GAP, None),
        ("joints", LoopEnd.SAFE_FAULT, StepStatus.NON_FINITE_STATE),
        ("plant safe", LoopEnd.SAFE_PLANT, None),
    ],
)
def test_each_watchdog_rule_latches_safe_in_the_period_it_detects(tmp_path, fault, end, status):
    """A gap of 30 frames (> max_sequence_gap 20), a frame of 2 joints for a 3-joint law, a frame
    flagged SAFE by the plant: each answered SAFE at once, the run ended after safe_periods."""
    scenario = _scenario("paper-exp")
    run = _recorded(scenario, "nnsmc", 60)
    link = InProcessLink()
    step, _ = _step(scenario, "nnsmc")
    spec = LoopSpec(
        period=scenario.dt, lockstep=True, safe_periods=2, log=str(tmp_path / "w.log"), **QUIET
    )
    thread, box = _looping(step, link.controller, spec)
    driver = Driver(link.plant, run.q, run.v, scenario.dt)
    for k in range(10):
        driver.send(k)
        assert driver.answer() is not None
    zeros = np.zeros(3)
    if fault == "gap":
        driver.send(40)
    elif fault == "joints":
        link.plant.write_sensor(
            SensorFrame(10, 10 * scenario.dt, run.q[10][:2], run.v[10][:2], zeros[:2], zeros[:2])
        )
    else:
        frame = SensorFrame(10, 10 * scenario.dt, run.q[10], run.v[10], zeros, zeros, SensorFlag.SAFE)
        link.plant.write_sensor(frame)
    answer = driver.answer()
    assert answer is not None and answer.flags & CommandFlag.SAFE, f"{fault}: answered SAFE at once"
    if status is not None:
        assert answer.status == status, fault
    driver.send(41 if fault == "gap" else 11)
    while not driver.commands[-1].flags & CommandFlag.STOP:  # SAFE, then STOP (the newest may be either)
        if driver.answer(1.0) is None:
            break
    thread.join(10.0)
    report = box["report"]
    assert report.end is end and report.first_safe_period == 10 == report.fault_period, report.lines()
    assert driver.commands[-1].flags & CommandFlag.STOP
