"""The loop's log file, read back as a :class:`~nnsmc_pin.simulation.result.SimulationResult`.

The loop runner (``src/cpp/nnsmc/realtime/loop_log.hpp``, layout in ``loop_log_spec.hpp``) writes
fixed-width rows of float64 after a 64-byte header, and keeps the rows not yet written in a ring, a
memory-mapped file beside the log (``<log>.ring``). The ring is in the page cache, so a loop killed
with ``kill -9`` loses no row it published: :func:`read_loop_log` takes the log's whole rows, then the
ring's rows after them. A clean end drains the ring and removes it.

Columns of a row: ``index, sequence, t, status, flags, wake_latency, compute_time``, then ``q, v``
(as the controller read them), ``q_ref, v_ref``, the law's torque ``tau_cmd``, the torque sent
``tau`` (``n`` each), then the adapted gains (the step's ``log_gains``).
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ResultFileError
from nnsmc_pin.simulation.result import SimulationResult

HEADER_BYTES = 64
"""The header of the log and of its ring: ``magic[8], version, width, joints, gains (u32),
period (f64), capacity (u64)``, little-endian, padded to 64 bytes."""

VERSION = 1
SCALARS = ("index", "sequence", "t", "status", "flags", "wake_latency", "compute_time")
"""The scalar columns that open each row, in order."""

_HEADER = struct.Struct("<8sIIIIdQ")
_COUNTERS = struct.Struct("<QQ")  # the ring's written and drained, after its header


@dataclass(frozen=True)
class LoopLogRows:
    """A loop log's rows and layout.

    Attributes:
        rows: The rows, in order of their index. Shape (T, width).
        joints: n.
        gains: Adapted-gain columns.
        period: The control period [s].
        recovered: Rows taken from the ring (a loop that did not end cleanly).
    """

    rows: NDArray[np.float64]
    joints: int
    gains: int
    period: float
    recovered: int

    def column(self, name: str) -> NDArray[np.float64]:
        """A scalar column by its name in :data:`SCALARS`."""
        return self.rows[:, SCALARS.index(name)]

    def block(self, i: int) -> NDArray[np.float64]:
        """Block ``i`` of the n-wide blocks ``q, v, q_ref, v_ref, tau_cmd, tau``. Shape (T, n)."""
        start = len(SCALARS) + i * self.joints
        return self.rows[:, start : start + self.joints]


def _header(path: Path, raw: bytes, magic: bytes) -> tuple[int, int, int, float, int]:
    if len(raw) < HEADER_BYTES:
        raise ResultFileError(f"{path} is not a loop log: {len(raw)} bytes, shorter than its header.")
    found, version, width, joints, gains, period, capacity = _HEADER.unpack_from(raw)
    if found != magic or version != VERSION:
        raise ResultFileError(
            f"{path} is not a loop log of version {VERSION} (magic {found!r}, version {version}); "
            "read a file that `nnsmc-pin run-loop --log` or LoopSpec.log wrote."
        )
    if width != len(SCALARS) + 6 * joints + gains:
        raise ResultFileError(
            f"{path}: a row of {width} doubles does not fit {joints} joints and {gains} gains."
        )
    return width, joints, gains, period, capacity


def read_loop_rows(path: str | os.PathLike[str]) -> LoopLogRows:
    """The rows of the loop log at ``path``, with the rows its ring still holds.

    Raises:
        ResultFileError: ``path`` is missing or is not a loop log (the message says why).
    """
    path = Path(path)
    if not path.is_file():
        raise ResultFileError(f"Cannot read the loop log {path}: it does not exist.")
    raw = path.read_bytes()
    width, joints, gains, period, _ = _header(path, raw, b"NNSMCLOG")
    whole = (len(raw) - HEADER_BYTES) // (8 * width)  # a row cut short by a kill is dropped
    rows = np.frombuffer(raw, dtype="<f8", count=whole * width, offset=HEADER_BYTES).reshape(
        whole, width
    )
    recovered = 0
    ring = path.with_name(path.name + ".ring")
    if ring.is_file():
        ring_raw = ring.read_bytes()
        ring_width, _, _, _, capacity = _header(ring, ring_raw, b"NNSMCRNG")
        if ring_width != width or len(ring_raw) != HEADER_BYTES + 64 + 8 * capacity * width:
            raise ResultFileError(
                f"{ring} does not belong to {path}: its rows are {ring_width} wide, or it is cut short; "
                "read the log without it (move the .ring file away)."
            )
        written, _ = _COUNTERS.unpack_from(ring_raw, HEADER_BYTES)
        body = np.frombuffer(ring_raw, dtype="<f8", offset=HEADER_BYTES + 64).reshape(-1, ring_width)
        missing = [i for i in range(whole, written) if written - i <= capacity]
        if missing:
            extra = body[[i % capacity for i in missing]]
            rows = np.vstack([rows, extra])
            recovered = len(missing)
    index = rows[:, 0]
    if not np.array_equal(index, np.arange(len(index))):
        bad = int(np.flatnonzero(index != np.arange(len(index)))[0])
        raise ResultFileError(f"{path}: row {bad} has the index {index[bad]:g}: the log is damaged.")
    return LoopLogRows(np.array(rows), joints, gains, period, recovered)


def read_loop_log(
    path: str | os.PathLike[str],
    controller: str = "",
    scenario: str = "",
    gain_names: tuple[str, ...] = (),
) -> SimulationResult:
    """The loop log at ``path`` as a result (``mode="realtime"``).

    ``q``/``v`` are the controller's reading (it does not know the plant's true state; they are
    also ``q_measured``/``v_measured``), ``tau`` the torque sent, ``tau_cmd`` the law's, and
    ``payload_mass`` zeros (the controller does not know it). The loop's own columns are
    :attr:`~SimulationResult.signals`: ``sequence, frame_t, status, flags, wake_latency,
    compute_time`` (shape (T,)). ``t`` is the period's time on the loop's grid, ``index * period``
    from the first frame's ``t``. ``gain_names`` names the gain blocks (as the controller's
    ``adapted_gains()``); without it they are ``gain_0, gain_1, ...``.

    Raises:
        ResultFileError: As :func:`read_loop_rows`, or gain names that do not divide its gain columns.
    """
    log = read_loop_rows(path)
    n = log.joints
    names = list(gain_names) or [f"gain_{i}" for i in range(log.gains // n if n else 0)]
    if names and log.gains % len(names):
        raise ResultFileError(f"{path}: {log.gains} gain columns do not divide into {names}.")
    width = log.gains // len(names) if names else 0
    start = len(SCALARS) + 6 * n
    gains = {
        name: log.rows[:, start + i * width : start + (i + 1) * width].copy()
        for i, name in enumerate(names)
    }
    index = log.column("index")
    frame_t = log.column("t")
    t0 = float(frame_t[0]) if len(frame_t) else 0.0
    signals = {"frame_t": frame_t, "sequence": log.column("sequence"), "status": log.column("status")}
    signals.update({name: log.column(name) for name in ("flags", "wake_latency", "compute_time")})
    q, v = log.block(0), log.block(1)
    return SimulationResult(
        t=t0 + index * log.period,
        q=q.copy(),
        v=v.copy(),
        q_ref=log.block(2).copy(),
        v_ref=log.block(3).copy(),
        tau=log.block(5).copy(),
        tau_cmd=log.block(4).copy(),
        payload_mass=np.zeros(len(index)),
        gains=gains,
        controller=controller,
        scenario=scenario,
        dt=log.period,
        mode="realtime",
        log_period=log.period,
        q_measured=q.copy(),
        v_measured=v.copy(),
        signals={name: np.array(value) for name, value in signals.items()},
        metadata={
            "loop_log": str(path),
            "recovered_rows": log.recovered,
            "payload_mass": "unknown (zeros)",
        },
        engine="native",
    )
