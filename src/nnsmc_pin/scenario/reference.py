"""A scenario's ``[reference]`` table read into the joint reference, in radians."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from nnsmc_pin.exceptions import NnsmcError
from nnsmc_pin.schema import Source
from nnsmc_pin.trajectory import SinusoidalReference, SplineReference, load_reference_table

Reference = SinusoidalReference | SplineReference
"""The joint references a scenario may give."""


def parse_reference(
    values: dict[str, Any], n: int, path: Path, source: Source, joints: Any
) -> Reference:
    """The ``[reference]`` table's reference for ``n`` joints: a sinusoid, waypoints or a table file.

    Args:
        values: The table, validated against its schema (angles in degrees).
        n: Joints of the robot.
        path: The scenario file, whose folder a relative ``file`` is taken from.
        source: Where the table was read, for the errors.
        joints: ``joints(table, key, value)``, a value broadcast to one entry per joint.

    Raises:
        SchemaError: A shape that is not the robot's, a table file that is missing, or a reference
            the trajectory refuses, named by its key and line.
    """
    kind = values["kind"]
    try:
        if kind == "sinusoid":
            return SinusoidalReference.from_degrees(
                *(
                    joints("reference", key, values[key])
                    for key in ("offset_deg", "amplitude_deg", "period", "phase_deg")
                )
            )
        if kind == "waypoints":
            positions = values["positions_deg"]
            if positions.shape[1:] != (n,):
                raise source.error(
                    ("reference",),
                    "positions_deg",
                    f"needs rows of {n} joint positions, got shape {positions.shape}.",
                )
            return SplineReference.from_waypoints(values["times"], np.deg2rad(positions))
        file = Path(values["file"])
        resolved = file if file.is_absolute() else path.parent / file
        if not resolved.is_file():
            what = "is a folder, not a table file" if resolved.is_dir() else "does not exist"
            relative = (
                ""
                if file.is_absolute()
                else "; a relative path is taken from the scenario's folder, "
                + (str(path.parent.resolve()) if source.path else "the working directory")
            )
            raise source.error(
                ("reference",),
                "file",
                f"{values['file']!r}: {resolved.resolve()} {what}{relative}; write a .csv "
                "(columns t, q1..qn) or a .npz (arrays t, q_d) there, or fix the path.",
            )
        return load_reference_table(resolved, n)
    except NnsmcError as e:
        if getattr(e, "key", None):
            raise
        raise source.error(("reference",), None, str(e)) from e
