"""Loading a robot: the bundled manipulator of the paper, a URDF file, or an example-robot-data name.

The model itself, with the dynamics terms of eq. (1), is
:class:`~nnsmc_pin.model.robot_model.RobotModel`, re-exported here.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import pinocchio as pin

from nnsmc_pin.exceptions import ModelStructureError
from nnsmc_pin.model.example_robots import load_example_robot
from nnsmc_pin.model.loading import (
    build_model_from_urdf,
    build_model_from_xml,
    build_visual_model,
    robot_source,
)
from nnsmc_pin.model.params import ManipulatorParams
from nnsmc_pin.model.robot_model import PayloadAttachment, RobotModel
from nnsmc_pin.model.urdf import manipulator_urdf
from nnsmc_pin.resources import bundled_urdf

__all__ = [
    "PAPER_ROBOT",
    "PayloadAttachment",
    "RobotModel",
    "load_robot",
    "manipulator",
    "require_paper_structure",
]

PAPER_ROBOT = "manipulator_3dof"
"""Name of the bundled model of the paper's manipulator."""


def manipulator(params: ManipulatorParams | None = None) -> RobotModel:
    """The paper's 3-DOF manipulator built from parameters (Table 1 by default)."""
    text = manipulator_urdf(params)
    model = build_model_from_xml(text)
    visual = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.VISUAL)
    return RobotModel(model, "tool", PAPER_ROBOT, visual)


def load_robot(
    source: str | os.PathLike[str] | None = None,
    ee_frame: str | None = None,
    package_dirs: Sequence[str] = (),
) -> RobotModel:
    """Load a robot.

    Args:
        source: None (or ``"manipulator_3dof"``) for the bundled 3-DOF manipulator of the paper;
            the path of a fixed-base URDF file, which must end in ``.urdf``; or the name of an
            example-robot-data robot such as ``"ur5"`` or ``"panda"`` (needs the ``robots``
            extra). Only the suffix tells a path from a name, never what exists on disk. The
            fingers of an arm's gripper (joints whose name contains ``"finger"``, below a joint
            whose name does not) are locked: the Panda's two, leaving its 7-DOF arm. A robot
            named a finger from its root joint (``"finger_edu"``) keeps all its joints.
        ee_frame: End-effector frame. By default ``"tool"`` for the bundled robot, ``"tool0"`` for
            UR robots, ``"panda_hand_tcp"`` for the Panda, and the last body frame otherwise.
        package_dirs: Folders that ``package://`` mesh paths of a URDF file resolve against.

    Returns:
        The robot model, with its visual geometry.

    Raises:
        UrdfNotFoundError: ``source`` names no existing file.
        RobotSourceError: ``source`` is not a ``str`` or path, or is a path without ``.urdf``.
        ModelLoadError: The URDF is malformed, a mesh is missing, or the name is unknown.
        ModelStructureError: The robot is not fixed-base and fully actuated.
    """
    if source is None or source == PAPER_ROBOT:
        source = bundled_urdf()
        ee_frame = ee_frame or "tool"
    path = robot_source(source)
    if isinstance(path, Path):
        model = build_model_from_urdf(path)
        visual = build_visual_model(model, path, package_dirs)
        name = PAPER_ROBOT if path == bundled_urdf() else path.stem
        return RobotModel(model, ee_frame, name, visual)
    return load_example_robot(path, ee_frame)


def require_paper_structure(robot: RobotModel) -> None:
    """Check that a model has the 3 joints that the paper-specific helpers assume.

    Raises:
        ModelStructureError: The model does not have exactly 3 joints.
    """
    if robot.nv != 3:
        raise ModelStructureError(
            f"Model {robot.name!r} has {robot.nv} joints {robot.joint_names}; this helper is "
            "for the paper's 3-DOF manipulator. Use load_robot() for that model."
        )
