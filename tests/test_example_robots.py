"""Robots from example-robot-data, and visual geometry with meshes."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import ModelLoadError, ModelStructureError, load_robot

pytest.importorskip("example_robot_data")


@pytest.mark.parametrize(("name", "nv", "ee"), [("ur5", 6, "tool0"), ("panda", 7, "panda_hand_tcp")])
def test_example_robot_loads_as_fixed_base_arm(name, nv, ee):
    robot = load_robot(name)
    assert robot.nv == nv and robot.ee_frame == ee
    assert robot.visual_model is not None and robot.visual_model.ngeoms > 0
    m = robot.mass_matrix(robot.home)
    assert np.linalg.eigvalsh(m).min() > 0
    assert all("finger" not in joint for joint in robot.joint_names)


def test_floating_base_robot_is_rejected():
    with pytest.raises(ModelStructureError, match="free-flyer"):
        load_robot("anymal")


def test_unknown_name_lists_known_robots():
    with pytest.raises(ModelLoadError, match="ur5"):
        load_robot("no_such_robot")


def test_missing_mesh_is_a_clear_error(tmp_path):
    path = tmp_path / "meshy.urdf"
    path.write_text(
        "<robot name='m'><link name='a'/><link name='b'><inertial><mass value='1'/>"
        "<inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/></inertial>"
        "<visual><geometry><mesh filename='package://nowhere/link.stl'/></geometry></visual></link>"
        "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>"
        "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>"
    )
    with pytest.raises(ModelLoadError, match="mesh"):
        load_robot(path)
