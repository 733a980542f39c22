"""Generate the URDF of the paper's 3-DOF manipulator from its parameters.

The checked-in ``urdf/manipulator_3dof.urdf`` is :func:`manipulator_urdf` of the default
:class:`~nnsmc_pin.model.params.ManipulatorParams`; a test keeps the two identical.

Kinematics (see :mod:`nnsmc_pin.model.params` for why): ``joint1`` turns about the vertical ``z`` axis
at the base; ``joint2`` sits ``l1`` above it and ``joint3`` at the end of link 2, both turning about
``y``. With every angle zero the arm points straight up, and a positive ``q2`` or ``q3`` tips it
towards ``+x``. The ``tool`` frame is the end of link 3, where ``m3`` and any payload sit.

Dynamics: one point mass per link (zero rotational inertia), at the places Appendix A implies. Visual
geometry uses primitives only and carries no mass. The joint-3 hydraulic cylinder is drawn rigidly on
link 2 between its hinge at ``d1`` and joint 3, with its link-3 hinge at ``d2``; because ``d2`` is
small beside ``d1`` the real cylinder stays within about 8 deg of link 2 over the stroke. Joint limits
other than the cylinder's stroke, and effort and velocity limits, are not in the paper: they are wide
bounds of our own that the simulation does not enforce.
"""

from __future__ import annotations

import math

from nnsmc_pin.model.cylinder import HydraulicCylinder
from nnsmc_pin.model.params import ManipulatorParams

_MATERIALS = {
    "base_grey": (0.5, 0.5, 0.5),
    "column_slate": (0.35, 0.35, 0.42),
    "link2_blue": (0.12, 0.47, 0.71),
    "link3_orange": (1.0, 0.5, 0.05),
    "mass_red": (0.84, 0.15, 0.16),
    "cylinder_dark": (0.2, 0.2, 0.2),
    "rod_silver": (0.8, 0.8, 0.8),
}

_CYLINDER_OFFSET = 0.05  # [m] sideways (y) offset of the hydraulic cylinder from the links' axis
_EFFORT_LIMIT = 500.0  # [N m]
_VELOCITY_LIMIT = 5.0  # [rad/s]


def _num(x: float) -> str:
    return f"{x:.12g}"


def _xyz(x: float, y: float, z: float) -> str:
    return f"{_num(x)} {_num(y)} {_num(z)}"


def _visual(geometry: str, material: str, xyz: tuple[float, float, float], rpy: str = "0 0 0") -> str:
    return (
        f'    <visual>\n      <origin xyz="{_xyz(*xyz)}" rpy="{rpy}"/>\n'
        f"      <geometry>{geometry}</geometry>\n"
        f'      <material name="{material}"/>\n    </visual>\n'
    )


def _point_mass(mass: float, z: float) -> str:
    return (
        f'    <inertial>\n      <origin xyz="{_xyz(0, 0, z)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_num(mass)}"/>\n'
        '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>\n    </inertial>\n'
    )


def _cylinder(radius: float, length: float) -> str:
    return f'<cylinder radius="{_num(radius)}" length="{_num(length)}"/>'


def _sphere(radius: float) -> str:
    return f'<sphere radius="{_num(radius)}"/>'


def _revolute(name: str, parent: str, child: str, z: float, axis: str, lo: float, hi: float) -> str:
    return (
        f'  <joint name="{name}" type="revolute">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="{_xyz(0, 0, z)}" rpy="0 0 0"/>\n    <axis xyz="{axis}"/>\n'
        f'    <limit lower="{_num(lo)}" upper="{_num(hi)}" effort="{_num(_EFFORT_LIMIT)}" '
        f'velocity="{_num(_VELOCITY_LIMIT)}"/>\n  </joint>\n'
    )


def manipulator_urdf(params: ManipulatorParams | None = None) -> str:
    """Return the URDF text of the 3-DOF manipulator.

    Args:
        params: Masses, lengths and cylinder geometry; Table 1 of the paper by default.

    Returns:
        The URDF document as a string.
    """
    p = params or ManipulatorParams()
    cylinder = HydraulicCylinder.from_params(p)
    along_y = f"{_num(math.pi / 2)} 0 0"  # turns a primitive's z axis onto y, for joint housings
    barrel_length = 0.6 * p.d0
    rod_length = p.d1 - barrel_length
    hinge_on_link2 = p.l2 - p.d1

    materials = "".join(
        f'  <material name="{name}">\n    <color rgba="{_xyz(*rgb)} 1"/>\n  </material>\n'
        for name, rgb in _MATERIALS.items()
    )
    links = (
        '  <link name="base_link">\n'
        + _visual('<box size="0.2 0.2 0.04"/>', "base_grey", (0, 0, -0.02))
        + "  </link>\n"
        + '  <link name="link1">\n'
        + _point_mass(p.m1, p.l1 / 2)
        + _visual(_cylinder(0.035, p.l1), "column_slate", (0, 0, p.l1 / 2))
        + "  </link>\n"
        + '  <link name="link2">\n'
        + _point_mass(p.m2, p.l2)
        + _visual(_cylinder(0.045, 0.09), "column_slate", (0, 0, 0), along_y)
        + _visual(_cylinder(0.025, p.l2), "link2_blue", (0, 0, p.l2 / 2))
        + _visual(_sphere(0.045), "mass_red", (0, 0, p.l2))
        + _visual(_sphere(0.014), "cylinder_dark", (0, _CYLINDER_OFFSET, hinge_on_link2))
        + _visual(
            _cylinder(0.016, barrel_length),
            "cylinder_dark",
            (0, _CYLINDER_OFFSET, hinge_on_link2 + barrel_length / 2),
        )
        + _visual(
            _cylinder(0.007, rod_length),
            "rod_silver",
            (0, _CYLINDER_OFFSET, hinge_on_link2 + barrel_length + rod_length / 2),
        )
        + "  </link>\n"
        + '  <link name="link3">\n'
        + _point_mass(p.m3, p.l3)
        + _visual(_cylinder(0.035, 0.08), "column_slate", (0, 0, 0), along_y)
        + _visual(_cylinder(0.02, p.l3), "link3_orange", (0, 0, p.l3 / 2))
        + _visual(_sphere(0.04), "mass_red", (0, 0, p.l3))
        + _visual(_sphere(0.012), "rod_silver", (0, _CYLINDER_OFFSET, p.d2))
        + "  </link>\n"
        + '  <link name="tool"/>\n'
    )
    joints = (
        _revolute("joint1", "base_link", "link1", 0.0, "0 0 1", -math.pi, math.pi)
        + _revolute("joint2", "link1", "link2", p.l1, "0 1 0", -math.pi / 2, math.pi / 2)
        + _revolute("joint3", "link2", "link3", p.l2, "0 1 0", 0.0, cylinder.q3_max)
        + '  <joint name="tool_joint" type="fixed">\n'
        '    <parent link="link3"/>\n    <child link="tool"/>\n'
        f'    <origin xyz="{_xyz(0, 0, p.l3)}" rpy="0 0 0"/>\n  </joint>\n'
    )
    return (
        '<?xml version="1.0"?>\n'
        "<!-- Generated by nnsmc_pin.model.urdf.manipulator_urdf; edit the generator, not this "
        "file. -->\n"
        '<robot name="manipulator_3dof">\n' + materials + links + joints + "</robot>\n"
    )
