"""The plant server (issue 25 §2-3): a scenario's plant served over a link, and the safe states.

In lockstep, a controller on the other end of any transport reproduces ``simulate(..., mode="sampled",
engine="native")`` bit for bit, in-process, over shared memory and over UDP, and from another process
(the ``serve-plant`` command). In real time the watchdog latches the safe state when commands stop or
go stale, flags it and counts it. The hydraulic safe state (spools centred) is the same in both
engines, holds the arm to the drift its leakage allows, and keeps the oil and energy balances closed.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from test_plant_link import free_udp_ports, shm_name

from nnsmc_pin import _core
from nnsmc_pin.boundary import to_kernel
from nnsmc_pin.realtime import (
    CommandFlag,
    CommandFrame,
    InProcessLink,
    SensorFlag,
    ServeEnd,
    ServeMode,
    controller_link,
    plant_link,
    plant_run,
    serve_plant,
)
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.kernel_models import ModelParser
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.run_record import kernel_run
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.experiment import controller_run

DURATION = {"paper-exp": 1.0, "paper-bench": 0.5}


def compiled_step(scenario, name: str, duration: float):
    """The kernel's ControllerStep of controller ``name``'s run, its limits left to the plant.

    Without limits in the step its command is the law's torque, the simulator's ``tau_cmd``; the
    plant applies the actuator limits, as in the simulator.
    """
    record = kernel_run(controller_run(scenario, name, duration=duration))
    native = to_kernel(record, _core, ModelParser(record.dynamics.value))
    spec = _core.ControllerStepSpec()
    spec.controller, spec.reference, spec.dt = native.controller, native.reference, native.dt
    spec.dynamics = native.dynamics
    limits = _core.ActuatorSpec()
    limits.torque, limits.rate, limits.limited = np.full(record.q0.size, np.inf), np.zeros(0), False
    spec.limits = limits
    spec.position_min = spec.position_max = spec.velocity_limit = np.zeros(0)
    return _core.ControllerStep(spec)


def control(link, step=None, *, command=None, until=None, safe_from=None, stop_at=None, stale_from=None):
    """Answer the plant's frames until its END frame; the frames seen, by sequence.

    ``step`` computes each command (else ``command(frame)`` does); from ``until`` on no more are sent,
    from ``safe_from`` on they are flagged SAFE, at ``stop_at`` one flagged STOP is sent, and from
    ``stale_from`` on the command of that period is sent again and again.
    """
    seen: dict[int, object] = {}
    tau = np.zeros(3)
    while True:
        frame = link.read_sensor(1.0)
        if frame is None:
            continue
        if frame.flags & SensorFlag.END:
            seen[-1] = frame
            return seen
        k = frame.sequence
        if k in seen:  # sent again while the plant waits: answered once
            continue
        seen[k] = frame
        if until is not None and k >= until:
            continue
        flags, status = CommandFlag(0), 0
        if step is not None:
            status = int(step.step(frame.t, frame.q, frame.v, tau))
        else:
            tau = command(frame)
        if safe_from is not None and k >= safe_from:
            flags |= CommandFlag.SAFE
        if stop_at is not None and k >= stop_at:
            flags |= CommandFlag.STOP
        sequence = min(k, stale_from) if stale_from is not None else k
        link.write_command(CommandFrame(sequence, tau.copy(), status, flags))


def served(plant, spec, mode=ServeMode.LOCKSTEP, **options):
    """serve_plant in a thread; join() gives its PlantServerResult."""
    box = {}
    thread = threading.Thread(
        target=lambda: box.setdefault("r", serve_plant(spec, plant, mode, **options))
    )
    thread.start()

    def join():
        thread.join(300)
        return box["r"]

    return join


def ends(kind: str):
    """(controller end, plant end) of a transport."""
    if kind == "inprocess":
        link = InProcessLink()
        return link.controller, link.plant
    address = shm_name() if kind == "shm" else free_udp_ports()
    plant = plant_link(address)
    return controller_link(address), plant


def assert_same_run(served_result, reference, what):
    for name in ("q", "v", "tau", "tau_cmd", "q_measured", "v_measured"):
        a, b = getattr(served_result, name), getattr(reference, name)
        if b is None:
            assert a is None, name
            continue
        assert a.shape == b.shape, (name, a.shape, b.shape)
        assert np.array_equal(a, b), f"{what}: {name} differs by {np.max(np.abs(a - b))}"


@pytest.mark.parametrize("transport", ["inprocess", "shm", "udp"])
@pytest.mark.parametrize("controller", ["pd", "nnsmc"])
@pytest.mark.parametrize("name", ["paper-exp", "paper-bench"])
def test_lockstep_equals_the_sampled_simulation_bit_for_bit(name, controller, transport):
    scenario = load_scenario(name)
    duration = DURATION[name]
    reference = execute(controller_run(scenario, controller, duration=duration), "native")
    assert reference.mode == "sampled"
    controller_end, plant_end = ends(transport)
    join = served(plant_end, plant_run(scenario, duration))
    seen = control(controller_end, compiled_step(scenario, controller, duration))
    result = join()
    assert result.end is ServeEnd.FINISHED and result.periods == reference.t.size
    assert seen[-1].sequence == result.periods and result.stale_commands == 0
    assert_same_run(result.result, reference, f"{name} {controller} over {transport}")
    if name == "paper-bench":  # the frames carry the chambers' pressures
        assert all(f.flags & SensorFlag.PRESSURES for f in seen.values())
        np.testing.assert_array_equal(
            seen[1].p_a, reference.signals["p_a"][1], err_msg="frame 1's p_a: the state at period 1"
        )


def serve_plant_process(scenario: str, address: str, out, *options: str) -> subprocess.Popen:
    """``nnsmc-pin serve-plant`` of ``scenario`` on ``address`` in its own process, its log ``out``."""
    return subprocess.Popen(
        [sys.executable, "-m", "nnsmc_pin.cli", "serve-plant", "--scenario", scenario]
        + ["--link", address, *options, "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_a_plant_server_process_serves_the_simulated_run(tmp_path):
    """``nnsmc-pin serve-plant`` in its own process, the controller here, over shared memory."""
    scenario, address, out = load_scenario("paper-bench"), shm_name(), tmp_path / "plant.npz"
    reference = execute(controller_run(scenario, "nnsmc", duration=0.3), "native")
    server = serve_plant_process("paper-bench", address, out, "--lockstep", "--duration", "0.3")
    try:
        link = None
        while link is None:  # the server creates the segment once it has built its plant
            try:
                link = controller_link(address)
            except ConnectionError:
                assert server.poll() is None, server.communicate()
                time.sleep(0.05)
        control(link, compiled_step(scenario, "nnsmc", 0.3))
        stdout, stderr = server.communicate(timeout=120)
    finally:
        server.kill()
    assert server.returncode == 0, stderr
    assert "Served 300 of 300 periods" in stdout and stderr == ""
    assert not os.path.exists(f"/dev/shm/{address[4:]}")
    result = SimulationResult.load_npz(out)
    assert result.controller == "remote" and result.metadata["plant_server"]["end"] == "FINISHED"
    assert_same_run(result, reference, "serve-plant")


@pytest.mark.parametrize("number", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_a_signal_ends_serve_plant_with_one_line_and_its_log(tmp_path, number):
    address, out = free_udp_ports(), tmp_path / "plant.npz"
    server = serve_plant_process("paper-exp", address, out)
    assert server.stdout.readline().startswith("Serving the plant of paper-exp")
    frame = controller_link(address).read_sensor(60.0)  # the plant serves: it sent frame 0
    assert frame is not None and frame.sequence == 0
    server.send_signal(number)
    stdout, stderr = server.communicate(timeout=60)
    assert server.returncode == 128 + number, stderr  # 130 for either before
    assert stderr.count("\n") == 1 and stderr.startswith("nnsmc-pin: interrupted: served 0 of 20000"), (
        stderr
    )
    assert SimulationResult.load_npz(out).t.size == 0  # what was served, here nothing


def test_a_plant_server_killed_with_9_leaves_no_process_and_its_name_is_reused(tmp_path):
    address = shm_name()
    server = serve_plant_process("paper-exp", address, tmp_path / "plant.npz")
    assert server.stdout.readline().startswith("Serving")
    frame = controller_link(address).read_sensor(60.0)
    assert frame is not None and frame.sequence == 0  # it serves
    server.kill()
    assert server.wait(30) == -signal.SIGKILL
    with pytest.raises(ProcessLookupError):
        os.kill(server.pid, 0)  # reaped: no process is left
    again = serve_plant_process("paper-exp", address, tmp_path / "plant.npz")
    try:
        assert again.stdout.readline().startswith("Serving")  # the dead one's name is taken over
        frame = controller_link(address).read_sensor(60.0)
        assert frame is not None and frame.sequence == 0
        again.send_signal(signal.SIGTERM)
        _, stderr = again.communicate(timeout=60)
        assert again.returncode == 128 + signal.SIGTERM, stderr
    finally:
        again.kill()
    assert not os.path.exists(f"/dev/shm/{address[4:]}")


def test_a_stop_command_ends_the_run():
    controller, plant = ends("inprocess")
    scenario = load_scenario("paper-exp")
    join = served(plant, plant_run(scenario, 0.1))
    seen = control(controller, compiled_step(scenario, "pd", 0.1), stop_at=30)
    result = join()
    assert result.end is ServeEnd.STOPPED and result.periods == 30
    assert seen[-1].sequence == 30 and result.result.t.size == 30


def slow(scenario, dt=0.01):
    """The scenario at a period long enough for a Python controller on a loaded machine."""
    return dataclasses.replace(scenario, dt=dt, log_period=None)


@pytest.mark.parametrize("fault", ["commands stop", "commands go stale"])
def test_the_watchdog_latches_the_safe_state_and_flags_it(fault):
    """Real time: the answers stop (or repeat one sequence) after period K - 1 = 9; more than 5
    periods without a new command latch the safe state at period K + 5, which that period holds:
    torque sources then apply the brake -b v, to the end of the run, and every later frame says so.

    At 100 Hz (a Python controller on a loaded machine has 5 ms to answer); should an answer before
    K come late all the same, the run counts its period as missed, and the latch moves accordingly.
    """
    scenario = slow(load_scenario("paper-exp"))
    K, N, brake, periods = 10, 5, np.array([2.0, 1.0, 0.5]), 40
    controller, plant = ends("shm")
    join = served(plant, plant_run(scenario, 0.4), ServeMode.REAL_TIME, watchdog_periods=N, brake=brake)
    fault_options = {"until": K} if fault == "commands stop" else {"stale_from": K - 1}
    seen = control(controller, compiled_step(scenario, "pd", 0.4), **fault_options)
    result = join()
    assert result.end is ServeEnd.FINISHED and result.periods == periods
    late = result.missed_commands - (periods - K)  # answers before K that came late (0 when idle)
    assert late >= 0 and result.watchdog_trips == 1
    # a late answer is held when it comes (a new command): the latch may come a period later
    assert K + N - late <= result.safe_since <= K + N + (late > 0)
    assert result.safe_periods == periods - result.safe_since
    if fault == "commands go stale":  # each period's answer repeats K - 1 (one may come a period late)
        assert result.stale_commands >= periods - K - 1 - late
    flagged = [k for k, f in seen.items() if k >= 0 and f.flags & SensorFlag.SAFE]
    assert flagged == list(range(result.safe_since + 1, periods))  # from the next frame on, latched
    assert seen[-1].flags & SensorFlag.SAFE
    log, since = result.result, result.safe_since
    limit = log.torque_limit
    np.testing.assert_array_equal(
        log.tau[since:], np.clip(-brake * log.v[since:], -limit, limit), err_msg="the brake's torque"
    )


def test_torque_sources_apply_the_controllers_own_safe_torque():
    """A command flagged SAFE holds the safe state for its period; for torque sources that is the
    command's torque (the controller's own safe torque): the run is the simulated one, counted safe."""
    scenario = load_scenario("paper-exp")
    reference = execute(controller_run(scenario, "pd", duration=0.1), "native")
    controller, plant = ends("inprocess")
    join = served(plant, plant_run(scenario, 0.1))
    control(controller, compiled_step(scenario, "pd", 0.1), safe_from=20)
    result = join()
    assert result.end is ServeEnd.FINISHED and result.safe_periods == 80 and result.watchdog_trips == 0
    assert_same_run(result.result, reference, "SAFE from period 20")


def test_no_command_within_the_timeout_ends_the_run():
    controller, plant = ends("inprocess")
    start = time.monotonic()
    result = serve_plant(plant_run(load_scenario("paper-exp"), 0.1), plant, command_timeout=0.2)
    assert result.end is ServeEnd.NO_COMMAND and result.periods == 0 and result.result.t.size == 0
    assert time.monotonic() - start >= 0.2
    last = controller.read_sensor(0.0)
    assert last is not None and last.flags & SensorFlag.END and last.sequence == 0
