"""The plant link (issue 25 §2): one frame format in both languages, and its three transports.

The Python codec (:mod:`nnsmc_pin.realtime.frames`) writes the kernel's bytes exactly, and both refuse
the same bad frames for the same reason; every transport carries frames both ways, hands on the newest,
times out, and refuses what is not a frame; a shared-memory name outlives a plant killed with -9 and is
taken over by the next one, never from a live one.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
import uuid

import numpy as np
import pytest

from nnsmc_pin import _core
from nnsmc_pin.exceptions import FrameError, LinkError
from nnsmc_pin.realtime import (
    CommandFlag,
    CommandFrame,
    FrameCheck,
    InProcessLink,
    SensorFlag,
    SensorFrame,
    controller_link,
    decode_command,
    decode_sensor,
    encode_command,
    encode_sensor,
    plant_link,
)
from nnsmc_pin.realtime.frames import check_frame


def free_udp_ports() -> str:
    """``udp:PLANT:CONTROLLER`` on two ports the system just gave out."""
    sockets = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2)]
    for s in sockets:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return f"udp:{ports[0]}:{ports[1]}"


def shm_name() -> str:
    return f"shm:nnsmc-test-{uuid.uuid4().hex[:12]}"


def random_sensor(rng, n=None) -> SensorFrame:
    n = n or int(rng.integers(1, 17))
    return SensorFrame(
        sequence=int(rng.integers(0, 2**63)),
        t=float(rng.normal()),
        q=rng.normal(size=n),
        v=rng.normal(size=n),
        p_a=rng.normal(size=n) * 1e7,
        p_b=rng.normal(size=n) * 1e7,
        flags=SensorFlag(int(rng.integers(0, 16))),
    )


def random_command(rng, n=None) -> CommandFrame:
    n = n or int(rng.integers(1, 17))
    return CommandFrame(
        sequence=int(rng.integers(0, 2**63)),
        tau=rng.normal(size=n) * 100.0,
        status=int(rng.integers(-(2**31), 2**31)),
        flags=CommandFlag(int(rng.integers(0, 4))),
    )


def test_random_frames_encode_to_the_kernels_bytes_and_back(rng):
    for _ in range(200):
        s = random_sensor(rng)
        data = encode_sensor(s)
        kernel = _core.encode_sensor_frame(
            len(s.q), int(s.flags), s.sequence, s.t, s.q, s.v, s.p_a, s.p_b
        )
        assert data == kernel and len(data) == 536
        back = decode_sensor(data)
        for name in ("q", "v", "p_a", "p_b"):
            np.testing.assert_array_equal(getattr(back, name), getattr(s, name), err_msg=name)
        assert (back.sequence, back.t, back.flags) == (s.sequence, s.t, s.flags)
        c = random_command(rng)
        data = encode_command(c)
        assert data == _core.encode_command_frame(len(c.tau), int(c.flags), c.sequence, c.status, c.tau)
        assert len(data) == 152
        back = decode_command(data)
        np.testing.assert_array_equal(back.tau, c.tau, err_msg="tau")
        assert (back.sequence, back.status, back.flags) == (c.sequence, c.status, c.flags)


def test_a_nan_is_carried_not_refused(rng):
    """The codec checks the layout, not the values: a NaN q is the controller step's guard's fault."""
    s = random_sensor(rng, 3)
    s = SensorFrame(s.sequence, s.t, np.array([np.nan, 0.0, 1.0]), s.v, s.p_a, s.p_b)
    assert np.isnan(decode_sensor(encode_sensor(s)).q[0])


def _corrupt(data: bytes, at: int, value: int) -> bytes:
    return data[:at] + bytes([value]) + data[at + 1 :]


@pytest.mark.parametrize("sensor", [True, False])
def test_bad_frames_are_refused_alike_by_both_codecs(rng, sensor):
    good = encode_sensor(random_sensor(rng, 3)) if sensor else encode_command(random_command(rng, 3))
    bad = {
        FrameCheck.SIZE: (good[:-1], good + b"\0", b""),
        FrameCheck.MAGIC: (_corrupt(good, 0, ord("X")), _corrupt(good, 3, 0)),
        FrameCheck.VERSION: (_corrupt(good, 4, 2), _corrupt(good, 5, 1)),
        FrameCheck.JOINTS: (_corrupt(good, 6, 0), _corrupt(good, 6, 17), _corrupt(good, 6, 255)),
        FrameCheck.FLAGS: (_corrupt(good, 7, 16 if sensor else 4), _corrupt(good, 7, 128)),
    }
    if not sensor:
        bad[FrameCheck.RESERVED] = (_corrupt(good, 20, 1), _corrupt(good, 23, 128))
    assert check_frame(good, sensor) is FrameCheck.OK and _core.check_frame(good, sensor).value == 0
    decode = decode_sensor if sensor else decode_command
    for check, frames in bad.items():
        for data in frames:
            assert check_frame(data, sensor) is check
            assert _core.check_frame(data, sensor).value == check.value, (check, data[:8])
            with pytest.raises(FrameError) as error:
                decode(data)
            assert error.value.check == check.name and str(len(data)) in str(error.value)


def test_a_frame_of_the_other_kind_is_refused(rng):
    assert check_frame(encode_command(random_command(rng, 3)), True) is FrameCheck.SIZE
    sensor_sized = b"NNSC" + encode_sensor(random_sensor(rng, 3))[4:]
    assert check_frame(sensor_sized, True) is FrameCheck.MAGIC


def test_frames_that_cannot_be_encoded_are_refused():
    with pytest.raises(FrameError, match="1 to 16 joints"):
        encode_command(CommandFrame(0, np.zeros(17)))
    with pytest.raises(FrameError, match="expected n = 3"):
        encode_sensor(SensorFrame(0, 0.0, np.zeros(3), np.zeros(2), np.zeros(3), np.zeros(3)))


@pytest.fixture(params=["inprocess", "shm", "udp"])
def ends(request):
    """(controller end, plant end) of each transport."""
    if request.param == "inprocess":
        link = InProcessLink()
        yield link.controller, link.plant
        return
    address = shm_name() if request.param == "shm" else free_udp_ports()
    plant = plant_link(address)
    yield controller_link(address), plant


def test_every_transport_carries_frames_both_ways_and_times_out(ends, rng):
    controller, plant = ends
    assert controller.read_sensor(0.0) is None and plant.read_command(0.0) is None  # polls
    start = time.monotonic()
    assert controller.read_sensor(0.05) is None
    assert time.monotonic() - start >= 0.05  # it waited its timeout
    for k in range(20):
        s, c = random_sensor(rng, 3), random_command(rng, 3)
        assert plant.write_sensor(s)
        got = controller.read_sensor(1.0)
        assert got is not None and got.sequence == s.sequence
        np.testing.assert_array_equal(got.q, s.q, err_msg="q across the link")
        assert controller.write_command(c)
        back = plant.read_command(1.0)
        assert back is not None and back.sequence == c.sequence
        np.testing.assert_array_equal(back.tau, c.tau, err_msg="tau across the link")
    assert controller.read_sensor(0.0) is None  # each frame is read once
    assert controller.counters.received == 20 and plant.counters.received == 20
    assert controller.counters.timeouts == 3 and plant.counters.timeouts == 1
    assert plant.counters.sent == 20 and controller.counters.sent == 20


def test_a_read_gives_the_newest_frame(ends, rng):
    controller, plant = ends
    frames = [random_sensor(rng, 3) for _ in range(3)]
    for f in frames:
        plant.write_sensor(f)
    time.sleep(0.01)  # the datagrams are in
    got = controller.read_sensor(1.0)
    assert got is not None and got.sequence == frames[-1].sequence
    assert controller.read_sensor(0.0) is None


def test_a_waiting_read_wakes_when_a_frame_comes(ends, rng):
    import threading

    controller, plant = ends
    frame = random_command(rng, 3)
    threading.Timer(0.1, lambda: controller.write_command(frame)).start()
    start = time.monotonic()
    got = plant.read_command(5.0)
    assert got is not None and got.sequence == frame.sequence
    assert time.monotonic() - start < 4.0  # woken by the frame, not by the timeout


def test_udp_bytes_that_are_not_a_frame_are_refused_and_counted(rng):
    address = free_udp_ports()
    _, plant_port, controller_port = address.split(":")
    plant, controller = plant_link(address), controller_link(address)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as raw:
        raw.sendto(b"not a frame", ("127.0.0.1", int(plant_port)))
        raw.sendto(
            _corrupt(encode_command(random_command(rng, 3)), 6, 0), ("127.0.0.1", int(plant_port))
        )
    time.sleep(0.01)
    assert plant.read_command(0.5) is None
    assert plant.counters.refused == 2 and plant.counters.received == 0
    good = random_command(rng, 3)
    controller.write_command(good)
    assert plant.read_command(1.0).sequence == good.sequence  # the link goes on


@pytest.mark.parametrize(
    "address, words",
    [
        ("tcp:1234", "neither shm:NAME nor udp:PORT"),
        ("udp:port", "not a port number"),
        ("udp:70000", "not in 1..65535"),
        ("shm:", "1 to 200 characters"),
        ("shm:a/b", "without '/'"),
    ],
)
def test_bad_addresses_are_refused_with_a_fix(address, words):
    with pytest.raises(LinkError, match=words):
        plant_link(address)


def test_a_controller_without_its_plant_server_is_told_to_start_one():
    with pytest.raises(LinkError, match="no plant server.*serve-plant"):
        controller_link(shm_name())


def test_a_busy_udp_port_is_refused():
    address = free_udp_ports()
    port = int(address.split(":")[1])
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as holder:
        holder.bind(("127.0.0.1", port))
        with pytest.raises(LinkError, match=f"port {port}.*another process uses it"):
            plant_link(address)


HOLDER = """
import sys, time
from nnsmc_pin.realtime import plant_link, SensorFrame
import numpy as np
link = plant_link(sys.argv[1])
link.write_sensor(SensorFrame(7, 0.007, np.ones(3), np.zeros(3), np.zeros(3), np.zeros(3)))
print("ready", flush=True)
time.sleep(600)
"""


def _holder(address: str) -> subprocess.Popen:
    process = subprocess.Popen(
        [sys.executable, "-c", HOLDER, address], stdout=subprocess.PIPE, text=True
    )
    assert process.stdout.readline().strip() == "ready"
    return process


def test_shared_memory_crosses_processes_and_a_live_name_is_refused():
    address = shm_name()
    holder = _holder(address)
    try:
        controller = controller_link(address)  # another process's segment
        frame = controller.read_sensor(1.0)
        assert frame is not None and frame.sequence == 7
        np.testing.assert_array_equal(frame.q, np.ones(3), err_msg="q written by the other process")
        with pytest.raises(LinkError, match=f"held by a live plant server \\(pid {holder.pid}\\)"):
            plant_link(address)
    finally:
        holder.terminate()
        holder.wait(10)
    plant_link(address)  # the terminated holder's segment: taken over, and removed as it is dropped
    assert not os.path.exists(f"/dev/shm/{address[4:]}")


def test_a_name_left_by_a_plant_killed_with_9_is_taken_over():
    address = shm_name()
    name = address[4:]
    holder = _holder(address)
    os.kill(holder.pid, signal.SIGKILL)
    assert holder.wait(10) == -signal.SIGKILL  # the process is gone
    assert os.path.exists(f"/dev/shm/{name}")  # its segment is not
    plant = plant_link(address)  # the next server takes the name over
    controller = controller_link(address)
    assert controller.read_sensor(0.0) is None  # a fresh segment: the dead one's frame is gone
    plant.write_sensor(SensorFrame(8, 0.0, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)))
    assert controller.read_sensor(1.0).sequence == 8
    del plant
    assert not os.path.exists(f"/dev/shm/{name}")  # and removed when it closes
