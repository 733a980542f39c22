"""Identification data in: the project's run logs and a user's CSV or npz, filtered and differentiated.

A user's file, in SI units and radians, one row per sample:

- ``.csv``: a header row naming the columns ``t``, ``q1 .. qn``, optionally ``v1 .. vn``, and
  ``tau1 .. taun``, in any order; blank lines and lines starting with ``#`` are skipped.
- ``.npz``: arrays ``t`` (T,), ``q`` (T, n), optionally ``v`` (T, n), and ``tau`` (T, n).

A project log (:meth:`SimulationResult.save_npz`, either engine, any plant) gives the positions
the controller read (``q_measured`` when an encoder model ran, else ``q``) and the joint torque:
on a torque-source plant the applied ``tau``; on the hydraulic bench, the torque of the logged
chamber pressures, ``J(q) (p_a A_a - p_b A_b)`` (eq. 5; ``J = 1`` and ``A = D`` for a vane drive,
the cylinder's signed ``J_a3`` of eq. 4 for joint 3), as a bench with pressure sensors measures
it. That torque is the actuators' before their seals: the seal friction (Coulomb, viscous,
Stribeck and pressure-dependent) is part of what the fit sees at the joint, so its Coulomb and
viscous parts add to the identified joint friction and the rest (Stribeck, pressure) stays in the
residual. In a sampled run logged every period, each row's torque is held over the next period,
so the torque at ``t_k`` is taken as the mean of rows ``k - 1`` and ``k`` (half a period of each):
without it, a law whose torque chatters from one period to the next looks delayed by half a
period against its motion. Samples where an end stop pushes (``stop_torque`` nonzero) are
dropped: that torque is the structure's, and no regressor column models it.

Raw data go through :func:`~.filtering.prepare` (filter and differentiate) before the regressor.
"""

from __future__ import annotations

import csv
import os
import re
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import IdentificationError, ResultFileError
from nnsmc_pin.plant.hydraulics.capacity import TorqueCapacity
from nnsmc_pin.simulation.result import SimulationResult

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

COLUMNS = "t, q1..qn, [v1..vn], tau1..taun"
"""The column convention of a user's CSV (header names; SI units, radians)."""


@dataclass(frozen=True)
class IdentificationData:
    """Samples of a robot's motion and joint torques.

    Attributes:
        t: Time [s], increasing. Shape (T,).
        q: Joint positions [rad]. Shape (T, n).
        v: Joint velocities [rad/s], or None until :func:`~.filtering.prepare`. Shape (T, n).
        a: Joint accelerations [rad/s^2], or None until :func:`~.filtering.prepare`. Shape (T, n).
        tau: Joint torques [N m]. Shape (T, n).
        joint_names: The joints' names, or ``q1 .. qn`` when the file has none.
        source: Where the data came from (file, log, signals used).
        filtering: :func:`~.filtering.prepare`'s settings; empty for raw data.
    """

    t: Vector
    q: Matrix
    v: Matrix | None
    a: Matrix | None
    tau: Matrix
    joint_names: tuple[str, ...] = ()
    source: str = ""
    filtering: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        where = self.source or "the data"
        t = np.asarray(self.t, dtype=float).reshape(-1)
        arrays = {"q": self.q, "tau": self.tau, "v": self.v, "a": self.a}
        checked: dict[str, Matrix | None] = {}
        for name, value in arrays.items():
            if value is None:
                checked[name] = None
                continue
            array = np.asarray(value, dtype=float)
            if array.ndim == 1:
                array = array[:, None]
            if array.ndim != 2 or array.shape[0] != t.size:
                raise IdentificationError(
                    f"{where}: {name} needs one row per time ({t.size}), got shape {np.shape(value)}."
                )
            checked[name] = array
        q, tau = checked["q"], checked["tau"]
        assert q is not None and tau is not None
        if tau.shape != q.shape:
            raise IdentificationError(
                f"{where}: tau has {tau.shape[1]} joints and q {q.shape[1]}; give one torque per joint."
            )
        for name, values in (("t", t[:, None]), *checked.items()):
            if values is None:
                continue
            bad = ~np.all(np.isfinite(values), axis=1)
            if np.any(bad):
                row = int(np.flatnonzero(bad)[0])
                raise IdentificationError(
                    f"{where}: {name} is not finite at sample {row} (t = {float(t[row])!r}): "
                    f"{values[row].tolist()}; remove or repair that row."
                )
        steps = np.diff(t)
        if np.any(steps <= 0.0):
            row = int(np.flatnonzero(steps <= 0.0)[0]) + 1
            raise IdentificationError(
                f"{where}: t must increase, but t[{row}] = {float(t[row])!r} follows t[{row - 1}] "
                f"= {float(t[row - 1])!r}; sort the samples or remove the repeated time."
            )
        names = tuple(self.joint_names) or tuple(f"q{j + 1}" for j in range(q.shape[1]))
        if len(names) != q.shape[1]:
            raise IdentificationError(f"{where}: {len(names)} joint names for {q.shape[1]} joints.")
        object.__setattr__(self, "t", t)
        for name, values in checked.items():
            object.__setattr__(self, name, values)
        object.__setattr__(self, "joint_names", names)

    @property
    def nv(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    @property
    def samples(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    def window(self, start: int, stop: int) -> IdentificationData:
        """Samples ``start:stop`` (e.g. a held-out part)."""
        pick = slice(start, stop)
        return replace(
            self,
            t=self.t[pick],
            q=self.q[pick],
            v=None if self.v is None else self.v[pick],
            a=None if self.a is None else self.a[pick],
            tau=self.tau[pick],
        )


def bench_torque(result: SimulationResult) -> Matrix:
    """The joint torque of a bench log's chamber pressures, ``J(q) (p_a A_a - p_b A_b)`` [N m].

    Raises:
        IdentificationError: The log has no ``p_a``/``p_b`` signals or no recorded capacity.
    """
    fields = result.metadata.get("torque_capacity")
    if fields is None or "p_a" not in result.signals or "p_b" not in result.signals:
        raise IdentificationError(
            "A hydraulic bench log needs the signals p_a, p_b and the metadata torque_capacity "
            "(areas and the cylinder's hinges); re-run it with this version to record them."
        )
    capacity = TorqueCapacity.from_metadata(fields)
    force = result.signals["p_a"] * capacity.area_a - result.signals["p_b"] * capacity.area_b
    return capacity.jacobian(result.q) * force


def from_result(result: SimulationResult, source: str = "") -> IdentificationData:
    """The identification data of a run: measured positions and the joint torque (module docstring).

    Raises:
        IdentificationError: A bench log without its pressures, or no sample left.
    """
    name = source or f"the {result.controller or 'run'} log of {result.scenario or 'a scenario'}"
    q = result.q if result.q_measured is None else result.q_measured
    notes = ["q_measured" if result.q_measured is not None else "q (true)"]
    if "p_a" in result.signals or "torque_capacity" in result.metadata:
        tau = bench_torque(result)
        notes.append("tau = J (p_a A_a - p_b A_b) from the chamber pressures")
        keep = np.all(result.signals.get("stop_torque", np.zeros_like(tau)) == 0.0, axis=1)
        if not np.all(keep):
            notes.append(f"{int(np.sum(~keep))} samples at an end stop dropped")
    else:
        tau = result.tau
        keep = np.ones(result.t.size, dtype=bool)
        notes.append("tau (applied)")
        if result.mode == "sampled" and result.dt > 0.0 and np.isclose(result.log_period, result.dt):
            # Row k's torque is held over [t_k, t_k + dt): centre it on t_k, the mean over
            # [t_k - dt/2, t_k + dt/2], else a chattering law's torque lags its motion by dt/2.
            tau = np.vstack((tau[:1], 0.5 * (tau[1:] + tau[:-1])))
            keep[0] = False
            notes.append("held torque centred on the samples")
    if not np.any(keep):
        raise IdentificationError(f"{name}: every sample is at an end stop; nothing to identify.")
    return IdentificationData(
        result.t[keep],
        q[keep],
        None,
        None,
        tau[keep],
        (),
        f"{name} ({', '.join(notes)})",
    )


def load_log(path: str | os.PathLike[str]) -> IdentificationData:
    """A project log (``SimulationResult.save_npz``) or a user's npz (arrays ``t, q, [v], tau``).

    Raises:
        IdentificationError: The file is missing, unreadable, or lacks torques, naming the file.
    """
    file = Path(path)
    if file.suffix.lower() == ".csv":
        return load_csv(file)
    if not file.is_file():
        raise IdentificationError(f"Log {str(file)!r} does not exist; pass a .npz or .csv file.")
    try:
        with np.load(file, allow_pickle=False) as archive:
            keys = set(archive.files)
            arrays = {k: np.asarray(archive[k]) for k in keys if k in ("t", "q", "v", "tau")}
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as e:
        raise IdentificationError(f"Log {str(file)!r} is not an npz archive: {e}.") from e
    if "payload_mass" in keys and "controller" in keys:  # a SimulationResult
        try:
            result = SimulationResult.load_npz(file)
        except ResultFileError as e:
            raise IdentificationError(f"Log {str(file)!r}: {e}") from e
        return from_result(result, f"log {file.name}")
    missing = [k for k in ("t", "q", "tau") if k not in arrays]
    if missing:
        raise IdentificationError(
            f"Log {str(file)!r} has no array{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
            f"(it has {sorted(keys)}); a user's npz needs t (T,), q (T, n), tau (T, n) and may "
            "have v (T, n), in SI units and radians."
        )
    return IdentificationData(
        arrays["t"], arrays["q"], arrays.get("v"), None, arrays["tau"], (), f"file {file.name}"
    )


def load_csv(path: str | os.PathLike[str]) -> IdentificationData:
    """A user's CSV with the columns :data:`COLUMNS` named in its header.

    Raises:
        IdentificationError: A missing file, a header without ``t``, ``q1..qn`` or ``tau1..taun``,
            an unknown column, a non-numeric cell (with its line), or bad samples.
    """
    file = Path(path)
    where = f"CSV {str(file)!r}"
    if not file.is_file():
        raise IdentificationError(f"{where} does not exist; pass the path of a .csv file.")
    rows: list[list[str]] = []
    lines: list[int] = []
    with file.open(newline="", encoding="utf-8") as handle:
        for number, row in enumerate(csv.reader(handle), start=1):
            if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
                continue
            rows.append([cell.strip() for cell in row])
            lines.append(number)
    if not rows:
        raise IdentificationError(f"{where} is empty; it needs a header {COLUMNS} and rows.")
    header, body = rows[0], rows[1:]
    pattern = re.compile(r"^(t|q\d+|v\d+|tau\d+)$")
    unknown = [name for name in header if not pattern.match(name)]
    if unknown:
        raise IdentificationError(
            f"{where}: unknown column{'s' if len(unknown) > 1 else ''} {unknown} in the header "
            f"(line {lines[0]}); the columns are {COLUMNS} (SI units, radians)."
        )
    n = sum(1 for name in header if name.startswith("q"))
    expected = {"t", *(f"q{j}" for j in range(1, n + 1)), *(f"tau{j}" for j in range(1, n + 1))}
    missing = sorted(expected - set(header))
    velocities = [f"v{j}" for j in range(1, n + 1)]
    has_v = any(name.startswith("v") for name in header)
    if has_v:
        missing += sorted(set(velocities) - set(header))
    if n == 0 or missing:
        raise IdentificationError(
            f"{where}: the header (line {lines[0]}) lacks {missing or ['q1']}; the columns are "
            f"{COLUMNS}."
        )
    values = np.empty((len(body), len(header)))
    for index, (row, line) in enumerate(zip(body, lines[1:], strict=True)):
        if len(row) != len(header):
            raise IdentificationError(
                f"{where}, line {line}: {len(row)} cells for {len(header)} columns."
            )
        try:
            values[index] = [float(cell) for cell in row]
        except ValueError as e:
            raise IdentificationError(f"{where}, line {line}: {e}; write numbers only.") from e
    column = {name: values[:, i] for i, name in enumerate(header)}

    def stack(prefix: str) -> Matrix:
        return np.column_stack([column[f"{prefix}{j}"] for j in range(1, n + 1)])

    return IdentificationData(
        column["t"],
        stack("q"),
        stack("v") if has_v else None,
        None,
        stack("tau"),
        (),
        f"file {file.name}",
    )
