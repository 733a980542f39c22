"""Reference tables from files, ``.npz`` or ``.csv``, as a :class:`~.spline.SplineReference`."""

from __future__ import annotations

import csv
import math
import re
import zipfile
import zlib
from collections.abc import Callable
from os import PathLike
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ReferenceDataError, ReferenceFileNotFoundError
from nnsmc_pin.trajectory.sample import ReferenceSample
from nnsmc_pin.trajectory.sinusoid import SinusoidalReference
from nnsmc_pin.trajectory.spline import SplineReference
from nnsmc_pin.validation import numpy_read_reason

TABLE_KEYS = ("t", "q_d", "v_d", "a_d")
"""The arrays of a ``.npz`` reference table: times, then positions, velocities, accelerations."""


class _TableSamples(NamedTuple):
    """A table's columns, as :meth:`SplineReference.from_samples` takes them (unchecked)."""

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64] | None
    a: NDArray[np.float64] | None


_COLUMN = re.compile(r"^(t|[qva])([1-9][0-9]*)?$")


def load_reference_table(path: str | PathLike[str], dof: int | None = None) -> SplineReference:
    """Read a table of reference samples and interpolate it with :meth:`SplineReference.from_samples`.

    Formats, in radians and seconds (SI inside the library, as a real task logs them):

    - ``.npz`` (``numpy.savez``): arrays ``t`` (T,) [s], ``q_d`` (T, n) [rad], and optionally
      ``v_d`` (T, n) [rad/s] and ``a_d`` (T, n) [rad/s^2].
    - ``.csv``: a header row naming the columns ``t``, ``q1 .. qn``, and optionally
      ``v1 .. vn`` and ``a1 .. an``, in any order; then one row per time. Blank lines and lines
      starting with ``#`` are skipped.

    Velocities and accelerations given are matched exactly at the samples (a quintic Hermite
    interpolant with both, a cubic one with velocities); positions alone get a C2 cubic spline.

    Args:
        path: The file.
        dof: Number of joints the table must have, or None to accept any.

    Raises:
        ReferenceFileNotFoundError: The file does not exist.
        ReferenceDataError: Another extension, an unreadable file, missing or unknown columns or
            arrays, bad samples (see :meth:`SplineReference.from_samples`), or not ``dof`` joints.
    """
    file = Path(path)
    suffix = file.suffix.lower()
    if suffix not in (".npz", ".csv"):
        raise ReferenceDataError(
            f"Reference table {str(file)!r} has the extension {suffix or '(none)'!r}: write it as "
            "a .csv (columns t, q1..qn) or a .npz (arrays t, q_d)."
        )
    if file.is_dir():
        raise ReferenceDataError(
            f"Reference table {str(file)!r} is a folder, not a .csv or .npz file; pass the file's path."
        )
    if not file.is_file():
        relative = (
            ""
            if file.is_absolute()
            else f" (a relative path is taken from the working directory, {Path.cwd()})"
        )
        raise ReferenceFileNotFoundError(
            f"Reference table {str(file)!r} does not exist; check the path{relative}."
        )
    samples = _read_npz(file) if suffix == ".npz" else _read_csv(file)
    joints = samples.q.shape[-1] if samples.q.ndim == 2 else None
    if dof is not None and joints is not None and joints != dof:
        raise ReferenceDataError(
            f"Reference table {str(file)!r} gives {joints} joint(s) but the robot has {dof}: "
            f"write one column per joint (q1..q{dof})."
        )
    try:
        return SplineReference.from_samples(*samples)
    except ReferenceDataError as e:
        raise ReferenceDataError(f"Reference table {str(file)!r}: {e}") from e


_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")
"""The first bytes of a zip archive (an .npz), or of an empty one."""
_NPY_MAGIC = b"\x93NUMPY"
"""The first bytes of an .npy file (one array)."""


def _read_npz(file: Path) -> _TableSamples:
    how = "write it with numpy.savez(path, t=..., q_d=...)"
    try:
        with file.open("rb") as stream:
            head = stream.read(6)
    except OSError as e:
        raise ReferenceDataError(f"Could not read {str(file)!r} ({e.strerror or e}); {how}.") from e
    if not head.startswith(_ZIP_MAGIC) and head != _NPY_MAGIC:
        # numpy would take such bytes for a pickle and suggest allow_pickle=True: never that.
        raise ReferenceDataError(
            f"Could not read reference table {str(file)!r} as a .npz archive: it starts with neither "
            f"a zip archive's nor an .npy file's header (another kind of file, or corrupt); {how}."
        )
    try:
        archive = np.load(file, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise ReferenceDataError(
            f"Could not read reference table {str(file)!r} as a .npz archive ({numpy_read_reason(e)}); "
            f"it may be cut short or corrupt; {how}."
        ) from e
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise ReferenceDataError(f"{str(file)!r} holds a single array, not a .npz archive; {how}.")
    with archive:
        unknown = sorted(set(archive.files) - set(TABLE_KEYS))
        missing = [key for key in ("t", "q_d") if key not in archive.files]
        if unknown or missing:
            raise ReferenceDataError(
                f"Reference table {str(file)!r}: "
                + (f"missing array(s) {missing}" if missing else f"unknown array(s) {unknown}")
                + f"; the arrays are t, q_d and optionally v_d, a_d (got {sorted(archive.files)})."
            )
        arrays: dict[str, NDArray[np.generic] | None] = {"v_d": None, "a_d": None}
        for key in archive.files:
            try:
                arrays[key] = archive[key]
            except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as e:
                raise ReferenceDataError(
                    f"Could not read array {key!r} of reference table {str(file)!r} "
                    f"({numpy_read_reason(e)}); {how}."
                ) from e
    return _TableSamples(arrays["t"], arrays["q_d"], arrays["v_d"], arrays["a_d"])  # type: ignore[arg-type]


def _read_csv(file: Path) -> _TableSamples:
    where = f"Reference table {str(file)!r}"
    try:
        text = file.read_text(encoding="utf-8-sig")  # a spreadsheet's byte-order mark is skipped
    except (OSError, UnicodeDecodeError) as e:
        raise ReferenceDataError(f"{where} could not be read as UTF-8 text ({e}).") from e
    lines = [
        (number, line)
        for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not lines:
        raise ReferenceDataError(f"{where} is empty: it needs a header row (t, q1..qn) and samples.")
    rows = list(csv.reader((line for _, line in lines), skipinitialspace=True))
    header = [name.strip() for name in rows[0]]
    columns = _csv_columns(header, where, lines[0][0])
    data = np.empty((len(rows) - 1, len(header)))
    for r, (row, (number, _)) in enumerate(zip(rows[1:], lines[1:])):
        if len(row) != len(header):
            raise ReferenceDataError(
                f"{where}, line {number}: {len(row)} values for {len(header)} columns "
                f"({', '.join(header)})."
            )
        for c, entry in enumerate(row):
            try:
                value = float(entry)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise ReferenceDataError(
                    f"{where}, line {number}, column {header[c]!r}: {entry!r} is not a finite number."
                )
            data[r, c] = value
    signals = {letter: data[:, indices] for letter, indices in columns.items() if letter != "t"}
    return _TableSamples(data[:, columns["t"][0]], signals["q"], signals.get("v"), signals.get("a"))


def _csv_columns(header: list[str], where: str, line: int) -> dict[str, list[int]]:
    """Column indices of ``t`` and of ``q``, ``v``, ``a`` by joint, checked complete."""
    fix = "the columns are t, q1..qn [rad], and optionally v1..vn [rad/s] and a1..an [rad/s^2]"
    repeated = sorted({name for name in header if header.count(name) > 1})
    if repeated:
        raise ReferenceDataError(f"{where}, line {line}: repeated column(s) {repeated}; {fix}.")
    unknown = [
        name
        for name in header
        if (match := _COLUMN.match(name)) is None or (match[1] == "t") != (match[2] is None)
    ]
    if unknown:
        raise ReferenceDataError(f"{where}, line {line}: unknown column(s) {unknown}; {fix}.")
    joints: dict[str, dict[int, int]] = {"q": {}, "v": {}, "a": {}}
    for position, name in enumerate(header):
        if name != "t":
            joints[name[0]][int(name[1:])] = position
    missing = [] if "t" in header else ["t"]
    count = max(joints["q"], default=0)
    if count == 0:
        missing.append("q1")
    for letter, found in joints.items():
        if found or letter == "q":
            missing += [f"{letter}{j}" for j in range(1, count + 1) if j not in found]
            extra = [f"{letter}{j}" for j in sorted(found) if j > count]
            if extra:
                raise ReferenceDataError(
                    f"{where}, line {line}: column(s) {extra} beyond the {count} joint(s) of the "
                    f"positions q1..q{count}; give each signal for the same joints."
                )
    if missing:
        raise ReferenceDataError(f"{where}, line {line}: missing column(s) {missing}; {fix}.")
    columns = {"t": [header.index("t")]}
    for letter, found in joints.items():
        if found:
            columns[letter] = [found[j] for j in range(1, count + 1)]
    return columns


def reference_table(
    reference: Callable[[float], ReferenceSample], times: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Positions, velocities and accelerations of any reference at ``times``. Each (len(t), n).

    Vectorized for :class:`SinusoidalReference` and :class:`SplineReference`; other references are
    sampled one time at a time.
    """
    if isinstance(reference, (SinusoidalReference, SplineReference)):
        return reference.table(times)
    samples = [reference(float(t)) for t in np.asarray(times, dtype=float)]
    q, v, a = (np.array([sample[i] for sample in samples]) for i in range(3))
    return q, v, a
