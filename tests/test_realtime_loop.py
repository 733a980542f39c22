"""The loop runner against plants over links: lockstep equal to the simulator, faults that end safe.

The controller is the compiled step of a registered law (``nnsmc_pin.realtime``), run by the kernel's
loop (``run_loop``); the plant is the kernel's plant server (``serve_plant``) in a thread, or a driver
written here that speaks the frame format (``nnsmc_pin.realtime.frames``) to inject faults.
"""

from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np
import pytest

from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.realtime import CompiledStep, StepStatus, scenario_step
from nnsmc_pin.realtime.compiled_step import step_spec
from nnsmc_pin.realtime.frames import CommandFlag, SensorFrame
from nnsmc_pin.realtime.loop_log import read_loop_log
from nnsmc_pin.realtime.loop_runner import LoopEnd, LoopSpec, run_loop
from nnsmc_pin.realtime.plant_link import InProcessLink, controller_link, plant_link
from nnsmc_pin.realtime.plant_server import ServeMode, plant_run, serve_plant
from nnsmc_pin.scenario import load_scenario
from nnsmc_pin.simulation.simulator import simulate

NAMES = list(CONTROLLERS)
QUIET = {"priority": 0, "lock_memory": False}  # no real-time requests in the tests


def _scenario(name: str):
    return replace(load_scenario(name), dynamics="pinocchio")


def _step(scenario, name: str) -> tuple[CompiledStep, object]:
    parts = scenario_step(scenario, name)
    return CompiledStep(step_spec(parts.controller, parts.reference, parts.limits, dynamics="pinocchio")), parts


def _served(scenario, address: str, periods: int, **options):
    """The plant server of ``scenario`` on ``address`` in a thread; its result in box["out"]."""
    spec = plant_run(scenario, duration=periods * scenario.dt)
    plant = plant_link(address)
    box: dict = {}
    thread = threading.Thread(target=lambda: box.update(out=serve_plant(spec, plant, **options)), daemon=True)
    thread.start()
    return thread, box


@pytest.mark.parametrize("scenario_name, periods", [("paper-exp", 300), ("paper-bench", 200)])
@pytest.mark.parametrize("transport", ["shm", "udp"])
@pytest.mark.parametrize("name", NAMES)
def test_lockstep_over_a_link_equals_the_sampled_native_run(tmp_path, scenario_name, periods, transport, name):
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
    ref = simulate(scenario, scenario_step(scenario, name).controller, mode="sampled", engine="native",
                   duration=periods * scenario.dt, dynamics="pinocchio")
    loop = read_loop_log(tmp_path / "loop.log", name, scenario.name, tuple(parts.controller.adapted_gains()))
    where = f"{name} on {scenario_name} over {transport}"
    for signal in ("q", "v", "tau"):
        np.testing.assert_array_equal(getattr(served, signal), getattr(ref, signal), err_msg=f"{where}: plant {signal}")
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
    return simulate(scenario, scenario_step(scenario, name).controller, mode="sampled", engine="native",
                    duration=periods * scenario.dt, dynamics="pinocchio")


@pytest.mark.parametrize("name", NAMES)
def test_a_nan_frame_ends_safe_in_its_own_period_and_leaves_the_law_untouched(tmp_path, name):
    scenario = _scenario("paper-exp")
    run = _recorded(scenario, name, 60)
    link = InProcessLink()
    step, _ = _step(scenario, name)
    spec = LoopSpec(period=scenario.dt, lockstep=True, safe_periods=5, log=str(tmp_path / "l.log"), **QUIET)
    box: dict = {}
    thread = threading.Thread(target=lambda: box.update(report=run_loop(step, link.controller, spec)), daemon=True)
    thread.start()
    driver = Driver(link.plant, run.q_measured if run.q_measured is not None else run.q, run.v, scenario.dt)
    bad = 40
    for k in range(bad):
        driver.send(k)
        assert driver.answer() is not None, f"{name}: no answer to frame {k}"
    before = step.state()
    gains = step.gains()
    q = driver.q[bad].copy()
    q[0] = np.nan
    driver.send(bad, q)
    safe = driver.answer()
    assert safe.sequence == bad and safe.flags & CommandFlag.SAFE, f"{name}: the NaN frame's answer is SAFE"
    assert safe.status == StepStatus.NON_FINITE_STATE
    assert np.all(np.isfinite(safe.tau)), f"{name}: the safe torque is finite"
    for k in range(bad + 1, bad + 8):  # the loop sends SAFE for safe_periods, then STOP
        driver.send(k)
        if driver.answer(1.0).flags & CommandFlag.STOP:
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
            assert np.all(np.isfinite(np.asarray(getattr(after, field), dtype=float))), f"{name}: {field} finite"
    log = read_loop_log(tmp_path / "l.log")
    np.testing.assert_array_equal(log.signals["sequence"][: bad + 1], np.arange(bad + 1), err_msg="every row logged")


def test_twenty_missed_frames_end_safe_on_the_twentieth(tmp_path):
    scenario = _scenario("paper-exp")
    run = _recorded(scenario, "nnsmc", 30)
    link = InProcessLink()
    step, _ = _step(scenario, "nnsmc")
    spec = LoopSpec(period=scenario.dt, lockstep=True, frame_timeout=0.01, missed_frames=20, safe_periods=3,
                    log=str(tmp_path / "m.log"), **QUIET)
    box: dict = {}
    thread = threading.Thread(target=lambda: box.update(report=run_loop(step, link.controller, spec)), daemon=True)
    thread.start()
    driver = Driver(link.plant, run.q, run.v, scenario.dt)
    for k in range(10):
        driver.send(k)
        driver.answer()
    first = driver.answer(2.0)  # the plant says nothing more: the loop misses 20 frames, then goes safe
    assert first is not None and first.flags & CommandFlag.SAFE and first.sequence == 9
    thread.join(10.0)
    report = box["report"]
    assert report.end is LoopEnd.SAFE_MISSED_FRAMES
    assert report.fault_period == 10 and report.first_safe_period == 10 + 19, report.lines()
    assert report.late_frames == 20 + 2
    log = read_loop_log(tmp_path / "m.log")
    assert len(log.t) == report.periods
