"""The nominal model file: identified parameters that a scenario's ``[nominal] model`` names.

A TOML file, written by ``nnsmc-pin identify`` (:func:`nnsmc_pin.identification.write_nominal`) and
read by the scenario loader (``[nominal] model = "ident/nominal.toml"``, relative to the scenario
file)::

    format = "nnsmc-pin nominal model"
    version = 1
    robot = "manipulator_3dof"
    method = "log_cholesky"
    joints = ["joint1", "joint2", "joint3"]
    order = ["m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"]

    [bodies]          # one row of `order` per joint: SI units, inertia about the joint frame
    joint1 = [5.0, 0.0, ...]

    [friction]        # optional: tau_f = viscous v + coulomb tanh(v / coulomb_smoothing)
    viscous = [...]
    coulomb = [...]
    coulomb_smoothing = 0.01

Every number is written with Python's shortest round-trip ``repr``, so a file read back gives the
same doubles: the round trip is exact. The controllers use the bodies' inertias; they know no
friction (as for every nominal model), so ``[friction]`` is a record of what was identified.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.inertial_parameters import (
    BODY_PARAMETER_NAMES,
    FrictionParameters,
    InertialParameters,
)

FORMAT = "nnsmc-pin nominal model"
"""The ``format`` line of a nominal model file."""

VERSION = 1
"""The file format's version."""


@dataclass(frozen=True)
class NominalFile:
    """What a nominal model file holds.

    Attributes:
        parameters: The bodies' parameters, with friction when the file has it.
        robot: The robot they were identified on (a name or URDF path, as recorded).
        method: The estimator that produced them.
        coulomb_smoothing: The friction model's smoothing velocity [rad/s], or None.
        path: The file read, or None.
        provenance: Free text fields of the file's ``[provenance]`` table.
    """

    parameters: InertialParameters
    robot: str = ""
    method: str = ""
    coulomb_smoothing: float | None = None
    path: Path | None = None
    provenance: dict[str, str] = field(default_factory=dict)


def _number(value: float) -> str:
    if not math.isfinite(value):
        raise ConfigurationError(f"A nominal model file holds finite numbers only, got {value!r}.")
    return repr(float(value))


def _numbers(values: Any) -> str:
    return "[" + ", ".join(_number(v) for v in np.asarray(values, dtype=float).reshape(-1)) + "]"


def _string(value: str) -> str:
    return '"' + str(value).replace("\\", "\\\\").replace('"', '\\"').replace("\n", " ") + '"'


def nominal_text(nominal: NominalFile) -> str:
    """The TOML text of a nominal model file."""
    params = nominal.parameters
    lines = [
        f"format = {_string(FORMAT)}",
        f"version = {VERSION}",
        f"robot = {_string(nominal.robot)}",
        f"method = {_string(nominal.method)}",
        "joints = [" + ", ".join(_string(j) for j in params.joint_names) + "]",
        "order = [" + ", ".join(_string(n) for n in BODY_PARAMETER_NAMES) + "]",
        "",
        "[bodies]",
        *(
            f"{_string(j)} = {_numbers(row)}"
            for j, row in zip(params.joint_names, params.bodies, strict=True)
        ),
    ]
    if params.friction is not None:
        lines += [
            "",
            "[friction]",
            f"viscous = {_numbers(params.friction.viscous)}",
            f"coulomb = {_numbers(params.friction.coulomb)}",
        ]
        if nominal.coulomb_smoothing is not None:
            lines.append(f"coulomb_smoothing = {_number(nominal.coulomb_smoothing)}")
    if nominal.provenance:
        lines += ["", "[provenance]"]
        lines += [f"{_string(k)} = {_string(v)}" for k, v in nominal.provenance.items()]
    return "\n".join(lines) + "\n"


def write_nominal_file(nominal: NominalFile, path: str | os.PathLike[str]) -> Path:
    """Write ``nominal`` to ``path`` (a ``.toml`` file). Returns the path."""
    out = Path(path)
    if out.suffix.lower() != ".toml":
        raise ConfigurationError(f"A nominal model file is TOML: name it *.toml, got {str(out)!r}.")
    out.write_text(nominal_text(nominal), encoding="utf-8")
    return out


def read_nominal_file(path: str | os.PathLike[str]) -> NominalFile:
    """Read a nominal model file.

    Raises:
        ConfigurationError: The file is missing, not TOML, not of this format, or its tables do not
            hold one row of ten finite numbers per joint; the message names the file and the entry.
    """
    file = Path(path)
    where = f"Nominal model file {str(file)!r}"
    if not file.is_file():
        raise ConfigurationError(
            f"{where} does not exist; write it with `nnsmc-pin identify` or fix the path."
        )
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ConfigurationError(f"{where} is not TOML: {e}.") from e
    if data.get("format") != FORMAT or data.get("version") != VERSION:
        raise ConfigurationError(
            f"{where} is not a nominal model file of version {VERSION} (format = {FORMAT!r}); got "
            f"format = {data.get('format')!r}, version = {data.get('version')!r}."
        )
    joints, order = data.get("joints"), data.get("order")
    if list(order or ()) != list(BODY_PARAMETER_NAMES):
        raise ConfigurationError(f"{where}: order must be {list(BODY_PARAMETER_NAMES)}, got {order!r}.")
    bodies = data.get("bodies", {})
    if not isinstance(joints, list) or not joints or set(bodies) != set(joints):
        raise ConfigurationError(
            f"{where}: [bodies] needs one row per joint of joints = {joints!r}, got {sorted(bodies)}."
        )
    try:
        rows = np.array([bodies[j] for j in joints], dtype=float)
        friction = None
        if "friction" in data:
            table = data["friction"]
            friction = FrictionParameters(
                np.array(table["viscous"], float), np.array(table["coulomb"], float)
            )
        parameters = InertialParameters(rows, tuple(joints), friction)
    except (ValueError, TypeError, KeyError) as e:
        raise ConfigurationError(f"{where}: {e}") from e
    smoothing = data.get("friction", {}).get("coulomb_smoothing")
    return NominalFile(
        parameters,
        str(data.get("robot", "")),
        str(data.get("method", "")),
        None if smoothing is None else float(smoothing),
        file,
        {str(k): str(v) for k, v in data.get("provenance", {}).items()},
    )
