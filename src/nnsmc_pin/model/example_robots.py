"""Robots from example-robot-data (the ``robots`` extra), as fixed-base, fully actuated models."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin

from nnsmc_pin.exceptions import ModelLoadError
from nnsmc_pin.model.loading import check_fully_actuated, check_meshes
from nnsmc_pin.model.robot_model import RobotModel

DEFAULT_EE_FRAMES = {"panda": "panda_hand_tcp"}
"""End-effector frames where the last body frame is not the tool; UR robots use ``tool0``."""


def _locked_joints(model: pin.Model) -> list[int]:
    """Joints to lock: the fingers of an arm's gripper, which the arm controllers do not drive.

    A gripper finger is a joint whose name contains ``"finger"`` and that hangs below a joint whose
    name does not (the Panda's ``panda_finger_joint1`` below ``panda_joint7``). A robot whose chain
    is named a finger from its root (``finger_edu``: ``finger_base_to_upper_joint``, ...) is the arm
    itself, and keeps every joint.
    """

    def below_arm_joint(joint: int) -> bool:
        parent = model.parents[joint]
        while parent > 0:
            if "finger" not in model.names[parent]:
                return True
            parent = model.parents[parent]
        return False

    return [
        i for i in range(1, model.njoints) if "finger" in model.names[i] and below_arm_joint(i)
    ]


def load_example_robot(name: str, ee_frame: str | None = None) -> RobotModel:
    """Load an example-robot-data robot by name, e.g. ``"ur5"`` or ``"panda"``.

    The fingers of an arm's gripper (joints named ``*finger*`` below a joint whose name is not) are
    locked at the SRDF's reference posture, which also becomes
    :attr:`RobotModel.home`. A robot is parsed once per process (about 1.7 s for the UR5, most of
    it example-robot-data's loader); each call returns new copies of its models.

    Raises:
        ModelLoadError: example-robot-data is not installed, or the name is unknown.
        ModelStructureError: The robot is floating-base (a free-flyer root) or has a joint with
            ``nq != nv``.
    """
    model, visual, home, frame = _parsed(name)
    return RobotModel(model.copy(), ee_frame or frame, name, visual.copy(), home.copy())


@functools.cache
def _parsed(name: str) -> tuple[pin.Model, pin.GeometryModel, np.ndarray, str | None]:
    try:
        import example_robot_data
    except ImportError as e:
        raise ModelLoadError(
            f"Robot {name!r} needs example-robot-data: install it with "
            "`pip install 'nnsmc-pin[robots]'`, or pass the path of a URDF file."
        ) from e
    known = sorted(example_robot_data.robots_loader.ROBOTS)
    if name not in known:
        raise ModelLoadError(
            f"Unknown robot {name!r}: not a URDF path and not an example-robot-data robot. "
            f"Known robots: {known}."
        )
    with_geometry = example_robot_data.load(name)
    model, visual = with_geometry.model, with_geometry.visual_model
    home = np.array(getattr(with_geometry, "q0", pin.neutral(model)))
    check_meshes(visual, f"Robot {name!r}")
    locked = _locked_joints(model)
    if locked:
        model, (visual,) = pin.buildReducedModel(model, [visual], locked, home)
        keep = [i for i in range(len(home)) if i not in {j - 1 for j in locked}]
        home = home[keep]
    check_fully_actuated(model, f"Robot {name!r}")
    frame = DEFAULT_EE_FRAMES.get(name, "tool0" if model.existFrame("tool0") else None)
    return model, visual, home, frame
