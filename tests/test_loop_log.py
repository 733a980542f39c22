"""The loop log's reader: the documented layout, the ring's recovery after a kill, bad files refused.

The files here are written by hand in the layout of ``src/cpp/nnsmc/realtime/loop_log_spec.hpp``;
the kernel's writer is checked against the reader by the loop's own tests (tests/test_realtime_loop.py).
"""

from __future__ import annotations

import struct

import numpy as np
import pytest

from nnsmc_pin.exceptions import ResultFileError
from nnsmc_pin.realtime.loop_log import HEADER_BYTES, SCALARS, read_loop_log, read_loop_rows

N, GAINS, PERIOD = 3, 6, 1e-3
WIDTH = len(SCALARS) + 6 * N + GAINS


def _header(magic: bytes, capacity: int = 0) -> bytes:
    raw = struct.pack("<8sIIIIdQ", magic, 1, WIDTH, N, GAINS, PERIOD, capacity)
    return raw + bytes(HEADER_BYTES - len(raw))


def _rows(first: int, count: int) -> np.ndarray:
    rows = np.random.default_rng(first).normal(size=(count, WIDTH))
    rows[:, 0] = np.arange(first, first + count)
    rows[:, 2] = rows[:, 0] * PERIOD
    return rows


def _write_log(path, rows: np.ndarray, cut: int = 0) -> None:
    raw = _header(b"NNSMCLOG") + rows.astype("<f8").tobytes()
    path.write_bytes(raw[: len(raw) - cut] if cut else raw)


def _write_ring(
    path, rows_by_index: dict[int, np.ndarray], capacity: int, written: int, drained: int
) -> None:
    body = np.zeros((capacity, WIDTH))
    for index, row in rows_by_index.items():
        body[index % capacity] = row
    counters = struct.pack("<QQ", written, drained) + bytes(48)
    path.write_bytes(_header(b"NNSMCRNG", capacity) + counters + body.astype("<f8").tobytes())


def test_a_clean_log_reads_as_a_result(tmp_path):
    rows = _rows(0, 50)
    _write_log(tmp_path / "run.log", rows)
    result = read_loop_log(tmp_path / "run.log", "nnsmc", "paper-exp", ("a", "b"))
    np.testing.assert_array_equal(
        result.q, rows[:, 7:10], err_msg="q is the first block after the scalars"
    )
    np.testing.assert_array_equal(result.tau, rows[:, 7 + 15 : 7 + 18], err_msg="tau is the sixth block")
    np.testing.assert_array_equal(
        result.tau_cmd, rows[:, 7 + 12 : 7 + 15], err_msg="tau_cmd is the fifth"
    )
    np.testing.assert_array_equal(result.gains["b"], rows[:, -3:], err_msg="gain blocks in order")
    np.testing.assert_allclose(result.t, np.arange(50) * PERIOD, err_msg="t on the loop's grid")
    assert result.mode == "realtime" and result.metadata["recovered_rows"] == 0


def test_a_killed_loop_loses_no_published_row(tmp_path):
    """The log holds rows 0..39 and half of row 40 (killed mid-write); the ring holds 35..59."""
    rows = _rows(0, 60)
    _write_log(tmp_path / "run.log", rows[:41], cut=8 * (WIDTH // 2))
    _write_ring(
        tmp_path / "run.log.ring", {i: rows[i] for i in range(28, 60)}, 32, written=60, drained=40
    )
    log = read_loop_rows(tmp_path / "run.log")
    np.testing.assert_array_equal(log.rows, rows, err_msg="every published row, once, in order")
    assert log.recovered == 20


def test_the_result_round_trips_through_npz(tmp_path):
    _write_log(tmp_path / "run.log", _rows(0, 10))
    result = read_loop_log(tmp_path / "run.log")
    path = result.save_npz(tmp_path / "run.npz")
    from nnsmc_pin.simulation.result import SimulationResult

    back = SimulationResult.load_npz(path)
    np.testing.assert_array_equal(
        back.signals["compute_time"], result.signals["compute_time"], err_msg="signals"
    )
    assert sorted(back.gains) == ["gain_0", "gain_1"]


@pytest.mark.parametrize(
    "raw, words",
    [
        (b"short", "shorter than its header"),
        (_header(b"NOTALOG!"), "not a loop log"),
        (None, "does not exist"),
    ],
)
def test_bad_files_are_refused_by_name(tmp_path, raw, words):
    path = tmp_path / "bad.log"
    if raw is not None:
        path.write_bytes(raw)
    with pytest.raises(ResultFileError, match=words):
        read_loop_rows(path)
