"""The bundled URDF: generated from parameters, loadable by Pinocchio and yourdfpy, consistent FK."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from nnsmc_pin import ManipulatorParams, load_robot, manipulator, manipulator_urdf
from nnsmc_pin.resources import bundled_urdf


def test_checked_in_urdf_is_the_generator_output():
    assert bundled_urdf().read_text() == manipulator_urdf(), (
        "urdf/manipulator_3dof.urdf is stale: regenerate it with "
        "python -c 'from nnsmc_pin import manipulator_urdf; print(manipulator_urdf(), end=\"\")'"
    )


def test_yourdfpy_validates_the_urdf():
    urdf = yourdfpy.URDF.load(str(bundled_urdf()))
    assert urdf.validate()
    assert urdf.actuated_joint_names == ["joint1", "joint2", "joint3"]


def test_forward_kinematics_agree_with_yourdfpy(robot, rng):
    urdf = yourdfpy.URDF.load(str(bundled_urdf()))
    links = [link.name for link in urdf.robot.links]
    for _ in range(50):
        q = rng.uniform(robot.model.lowerPositionLimit, robot.model.upperPositionLimit)
        urdf.update_cfg(q)
        placements = robot.frame_placements(q)
        for link in links:
            np.testing.assert_allclose(
                placements[link],
                urdf.get_transform(link, "base_link"),
                rtol=0,
                atol=1e-12,
                err_msg=f"link {link} at q={q}",
            )


def _without_visuals(text: str) -> str:
    return re.sub(r"\s*<visual>.*?</visual>", "", text, flags=re.DOTALL)


def test_visuals_do_not_change_dynamics(robot, rng):
    bare = pin.buildModelFromXML(_without_visuals(manipulator_urdf()))
    assert "<visual>" in manipulator_urdf()
    data = bare.createData()
    for _ in range(20):
        q, v = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3)
        np.testing.assert_allclose(
            pin.crba(bare, data, q),
            robot.mass_matrix(q),
            atol=1e-15,
            err_msg=f"CRBA of the URDF without visuals against the bundled model, q={q}",
        )
        np.testing.assert_allclose(
            pin.nonLinearEffects(bare, data, q, v),
            robot.nonlinear_effects(q, v),
            atol=1e-13,
            err_msg=f"nonlinear effects of the URDF without visuals against the bundled model, q={q}",
        )


def test_geometry_matches_appendix_a_reading(robot, params):
    """Upright at q = 0; joint 2 tips the arm towards +x; masses at the distal ends."""
    l1, l2, l3 = params.l1, params.l2, params.l3
    np.testing.assert_allclose(
        robot.ee_position(np.zeros(3)),
        [0, 0, l1 + l2 + l3],
        atol=1e-15,
        err_msg="end effector upright at q = 0: (0, 0, l1 + l2 + l3)",
    )
    q = np.array([0.0, np.pi / 2, 0.0])
    np.testing.assert_allclose(
        robot.ee_position(q),
        [l2 + l3, 0, l1],
        atol=1e-15,
        err_msg="joint 2 at 90 deg tips the arm towards +x: (l2 + l3, 0, l1)",
    )
    q = np.array([np.pi / 2, np.pi / 2, 0.0])
    np.testing.assert_allclose(
        robot.ee_position(q),
        [0, l2 + l3, l1],
        atol=1e-15,
        err_msg="joints 1 and 2 at 90 deg point the arm towards +y: (0, l2 + l3, l1)",
    )
    masses = [inertia.mass for inertia in robot.model.inertias[1:]]
    np.testing.assert_allclose(
        masses, [params.m1, params.m2, params.m3], err_msg="link masses against Table 1"
    )
    for inertia in robot.model.inertias[1:]:
        np.testing.assert_array_equal(
            inertia.inertia,
            np.zeros((3, 3)),
            err_msg="links are point masses: zero rotational inertia about the COM",
        )


def test_generator_follows_parameters():
    params = ManipulatorParams(m2=3.0, l2=0.6, l3=0.25)
    model = manipulator(params)
    np.testing.assert_allclose(
        model.ee_position(np.zeros(3)),
        [0, 0, 0.1 + 0.6 + 0.25],
        err_msg="end effector at q = 0 follows the generator's l1 + l2 + l3",
    )
    assert model.model.inertias[2].mass == pytest.approx(3.0)


def test_joint3_limits_are_the_cylinder_stroke(robot):
    from nnsmc_pin import HydraulicCylinder

    cylinder = HydraulicCylinder.from_params(ManipulatorParams())
    assert robot.model.lowerPositionLimit[2] == 0.0
    assert robot.model.upperPositionLimit[2] == pytest.approx(cylinder.q3_max, abs=1e-11)


def test_load_robot_default_is_bundled_file():
    assert load_robot().name == "manipulator_3dof"
    assert bundled_urdf().is_file()
