"""The plant link's frames in Python: the codec of the one binary layout, for users' drivers and tests.

A plant and its controller exchange two frames every control period (the layout and its offsets are
documented once, in ``src/cpp/nnsmc/realtime/plant_link_spec.hpp``; this module is its twin with the
:mod:`struct` module, held byte-equal to the kernel's codec by ``tests/test_plant_link.py``):

* the **sensor frame**, 536 bytes, plant to controller: magic ``b"NNSS"``, version 1, the joint count
  n (1 to 16), flags (:class:`SensorFlag`), the sequence k of the period, the time ``t = k dt`` [s],
  and ``q`` [rad], ``v`` [rad/s], ``p_a``, ``p_b`` [Pa] (the chambers' pressures, zero unless flagged);
* the **command frame**, 152 bytes, controller to plant: magic ``b"NNSC"``, version 1, n, flags
  (:class:`CommandFlag`), the sequence of the sensor frame it answers, the controller step's status
  code, a reserved zero word, and ``tau`` [N m].

Little-endian, fixed size: each array has 16 entries, those past n zero. :func:`decode_sensor` and
:func:`decode_command` refuse any other bytes with :class:`~nnsmc_pin.exceptions.FrameError`.
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import FrameError

Vector = NDArray[np.float64]

MAX_JOINTS = 16
"""The joints a frame holds at most: every array of a frame has this many entries."""
VERSION = 1
SENSOR_MAGIC = b"NNSS"
COMMAND_MAGIC = b"NNSC"
SENSOR_LAYOUT = struct.Struct(f"<4sHBBQd{4 * MAX_JOINTS}d")
"""magic, version, n, flags, sequence, t, then q, v, p_a, p_b of 16 entries each."""
COMMAND_LAYOUT = struct.Struct(f"<4sHBBQiI{MAX_JOINTS}d")
"""magic, version, n, flags, sequence, status, reserved, then tau of 16 entries."""
SENSOR_FRAME_BYTES = SENSOR_LAYOUT.size
COMMAND_FRAME_BYTES = COMMAND_LAYOUT.size
assert (SENSOR_FRAME_BYTES, COMMAND_FRAME_BYTES) == (536, 152), "the layout of plant_link_spec.hpp"


class SensorFlag(enum.IntFlag):
    """The sensor frame's flags (``plant_link_spec.hpp``'s ``SensorFlag``)."""

    PRESSURES = 1
    """``p_a``, ``p_b`` hold the chambers' pressures (a hydraulic plant)."""
    SAFE = 2
    """The plant is in its safe state (latched by its watchdog)."""
    FAULT = 4
    """The plant failed (a step that did not converge, a state outside its limits)."""
    END = 8
    """The last frame of the run; it carries the true state after the last period."""


class CommandFlag(enum.IntFlag):
    """The command frame's flags (``plant_link_spec.hpp``'s ``CommandFlag``)."""

    SAFE = 1
    """The controller asks for the safe state; ``tau`` is its own safe torque."""
    STOP = 2
    """End of the run: the plant answers with a frame flagged END and stops."""


class FrameCheck(enum.IntEnum):
    """Why bytes were refused as a frame (the kernel's ``FrameCheck``)."""

    OK = 0
    SIZE = 1
    MAGIC = 2
    VERSION = 3
    JOINTS = 4
    FLAGS = 5
    RESERVED = 6


@dataclass(frozen=True)
class SensorFrame:
    """One sensor frame: the plant's measurement of period ``sequence``.

    Attributes:
        sequence: The control period k.
        t: The plant's time ``k dt`` [s].
        q: Measured joint positions [rad]. Shape (n,).
        v: Measured joint velocities [rad/s]. Shape (n,).
        p_a: Chamber a pressures [Pa] gauge, zeros without :attr:`SensorFlag.PRESSURES`. Shape (n,).
        p_b: Chamber b pressures [Pa] gauge, likewise. Shape (n,).
        flags: :class:`SensorFlag` bits.
    """

    sequence: int
    t: float
    q: Vector
    v: Vector
    p_a: Vector
    p_b: Vector
    flags: SensorFlag = SensorFlag(0)


@dataclass(frozen=True)
class CommandFrame:
    """One command frame: the controller's answer to sensor frame ``sequence``.

    Attributes:
        sequence: The sensor frame's sequence it answers.
        tau: Joint torque command [N m]. Shape (n,).
        status: The controller step's status code (``StepStatus``, 0 for OK).
        flags: :class:`CommandFlag` bits.
    """

    sequence: int
    tau: Vector
    status: int = 0
    flags: CommandFlag = CommandFlag(0)


def _padded(values: ArrayLike, n: int, name: str) -> list[float]:
    array = np.asarray(values, dtype=float).reshape(-1)
    if array.size != n:
        raise FrameError(f"{name} has {array.size} entries, expected n = {n} (one per joint)", "JOINTS")
    return [*array.tolist(), *([0.0] * (MAX_JOINTS - n))]


def _joints(n: int) -> int:
    if not 1 <= n <= MAX_JOINTS:
        raise FrameError(f"a frame holds 1 to {MAX_JOINTS} joints, got n = {n}", "JOINTS")
    return n


def encode_sensor(frame: SensorFrame) -> bytes:
    """The 536 bytes of ``frame``.

    Raises:
        FrameError: The arrays are not of one length n in 1..16, or a flag is unknown.
    """
    n = _joints(np.size(frame.q))
    if int(frame.flags) & ~int(SensorFlag(15)):
        raise FrameError(f"unknown sensor flags {int(frame.flags):#x}; use SensorFlag", "FLAGS")
    arrays = [_padded(getattr(frame, name), n, name) for name in ("q", "v", "p_a", "p_b")]
    return SENSOR_LAYOUT.pack(
        SENSOR_MAGIC, VERSION, n, int(frame.flags), frame.sequence, frame.t, *sum(arrays, [])
    )


def encode_command(frame: CommandFrame) -> bytes:
    """The 152 bytes of ``frame``.

    Raises:
        FrameError: ``tau`` has not 1..16 entries, or a flag is unknown.
    """
    n = _joints(np.size(frame.tau))
    if int(frame.flags) & ~int(CommandFlag(3)):
        raise FrameError(f"unknown command flags {int(frame.flags):#x}; use CommandFlag", "FLAGS")
    return COMMAND_LAYOUT.pack(
        COMMAND_MAGIC,
        VERSION,
        n,
        int(frame.flags),
        frame.sequence,
        frame.status,
        0,
        *_padded(frame.tau, n, "tau"),
    )


def check_frame(data: bytes, sensor: bool) -> FrameCheck:
    """Why ``data`` is not a sensor (or command) frame, or :attr:`FrameCheck.OK`, as the kernel says."""
    layout, magic, known = (
        (SENSOR_LAYOUT, SENSOR_MAGIC, 15) if sensor else (COMMAND_LAYOUT, COMMAND_MAGIC, 3)
    )
    if len(data) != layout.size:
        return FrameCheck.SIZE
    if data[:4] != magic:
        return FrameCheck.MAGIC
    if int.from_bytes(data[4:6], "little") != VERSION:
        return FrameCheck.VERSION
    if not 1 <= data[6] <= MAX_JOINTS:
        return FrameCheck.JOINTS
    if data[7] & ~known:
        return FrameCheck.FLAGS
    if not sensor and data[20:24] != bytes(4):
        return FrameCheck.RESERVED
    return FrameCheck.OK


def _refuse(data: bytes, sensor: bool) -> None:
    check = check_frame(data, sensor)
    if check is not FrameCheck.OK:
        kind = "sensor" if sensor else "command"
        size = SENSOR_FRAME_BYTES if sensor else COMMAND_FRAME_BYTES
        raise FrameError(
            f"{len(data)} bytes starting {bytes(data[:8])!r} are not a version-{VERSION} {kind} frame "
            f"({check.name}); a {kind} frame is {size} bytes starting "
            f"{SENSOR_MAGIC if sensor else COMMAND_MAGIC!r} (nnsmc_pin.realtime.frames)",
            check.name,
        )


def decode_sensor(data: bytes) -> SensorFrame:
    """The sensor frame of ``data``.

    Raises:
        FrameError: ``data`` is not a sensor frame (its :attr:`~FrameError.check` says why).
    """
    _refuse(data, True)
    _, _, n, flags, sequence, t, *values = SENSOR_LAYOUT.unpack(data)
    q, v, p_a, p_b = (row.copy() for row in np.array(values).reshape(4, MAX_JOINTS)[:, :n])
    return SensorFrame(sequence, t, q, v, p_a, p_b, SensorFlag(flags))


def decode_command(data: bytes) -> CommandFrame:
    """The command frame of ``data``.

    Raises:
        FrameError: ``data`` is not a command frame (its :attr:`~FrameError.check` says why).
    """
    _refuse(data, False)
    _, _, n, flags, sequence, status, _, *tau = COMMAND_LAYOUT.unpack(data)
    return CommandFrame(sequence, np.array(tau[:n]), status, CommandFlag(flags))
