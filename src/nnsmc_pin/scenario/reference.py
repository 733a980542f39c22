"""A scenario's ``[reference]`` table read into the joint reference, in radians (metres if prismatic)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import NnsmcError
from nnsmc_pin.schema import Source
from nnsmc_pin.trajectory import SinusoidalReference, SplineReference, load_reference_table

Reference = SinusoidalReference | SplineReference
"""The joint references a scenario may give."""


def parse_reference(
    values: dict[str, Any],
    prismatic: dict[str, bool],
    path: Path,
    source: Source,
    joints: Any,
) -> Reference:
    """The ``[reference]`` table's reference for the robot's joints: a sinusoid, waypoints or a table.

    Positions are in degrees in the keys ending in ``_deg``, for an arm of revolute joints; an arm
    with a prismatic joint gives them in each joint's SI unit (``offset``, ``amplitude``,
    ``positions``: [rad] for a revolute joint, [m] for a prismatic one), since a length has no
    degrees.

    Args:
        values: The table, validated against its schema.
        prismatic: Whether each joint, by name and in order, is prismatic.
        path: The scenario file, whose folder a relative ``file`` is taken from.
        source: Where the table was read, for the errors.
        joints: ``joints(table, key, value)``, a value broadcast to one entry per joint.

    Raises:
        SchemaError: A shape that is not the robot's, a position in degrees for a prismatic joint,
            a position given twice or not at all, a table file that is missing, or a reference the
            trajectory refuses, named by its key and line.
    """
    kind = values["kind"]
    n = len(prismatic)

    def positions(key: str, to_array: Any) -> NDArray[np.float64]:
        in_degrees, in_si = values[f"{key}_deg"], values[key]
        if (in_degrees is None) == (in_si is None):
            given = "both" if in_degrees is not None else "neither"
            raise source.error(
                ("reference",),
                None,
                f"gives {given} of `{key}_deg` and `{key}`: write one, `{key}_deg` in [deg] for "
                f"revolute joints, or `{key}` in each joint's SI unit ([rad], [m] if prismatic).",
            )
        if in_si is not None:
            return to_array(key, in_si)
        angles = to_array(f"{key}_deg", in_degrees)  # one per joint, before what they are
        sliding = [name for name, is_prismatic in prismatic.items() if is_prismatic]
        if sliding:
            raise source.error(
                ("reference",),
                f"{key}_deg",
                f"gives degrees for the prismatic joint(s) {sliding}, whose position is a length: "
                f"write `{key}` instead, in [rad] for revolute joints and [m] for prismatic ones.",
            )
        return np.deg2rad(angles)

    try:
        if kind == "sinusoid":
            return SinusoidalReference(
                positions("offset", lambda key, value: joints("reference", key, value)),
                positions("amplitude", lambda key, value: joints("reference", key, value)),
                joints("reference", "period", values["period"]),
                np.deg2rad(joints("reference", "phase_deg", values["phase_deg"])),
            )
        if kind == "waypoints":

            def rows(key: str, value: NDArray[np.float64]) -> NDArray[np.float64]:
                if value.shape[1:] != (n,):
                    raise source.error(
                        ("reference",),
                        key,
                        f"needs rows of {n} joint positions, got shape {value.shape}.",
                    )
                return value

            return SplineReference.from_waypoints(values["times"], positions("positions", rows))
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
