"""Model out: the identified inertias written into a URDF, and the scenario's nominal model file.

:func:`write_urdf` rewrites each moving link's ``<inertial>`` (mass, centre of mass, inertia about
it, in the link's frame, which is Pinocchio's joint frame) and removes the ``<inertial>`` of links
fixed to it, whose inertia Pinocchio merges into that body and the identified one already holds.
It uses the standard library's XML parser; numbers are written with Python's round-trip ``repr``.

:func:`write_nominal` and :func:`read_nominal` are the file that a scenario's ``[nominal] model``
names (:mod:`nnsmc_pin.model.nominal_file`, which documents the format).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np

from nnsmc_pin.exceptions import ConfigurationError, IdentificationError, ModelLoadError
from nnsmc_pin.identification.estimators import Estimate
from nnsmc_pin.model.inertial_parameters import InertialParameters
from nnsmc_pin.model.nominal_file import NominalFile, read_nominal_file, write_nominal_file
from nnsmc_pin.model.robot import PAPER_ROBOT
from nnsmc_pin.resources import bundled_urdf


def _parameters(estimate: Estimate | InertialParameters) -> InertialParameters:
    if isinstance(estimate, InertialParameters):
        return estimate
    if estimate.full is None:
        raise IdentificationError(
            f"The {estimate.method} estimate has base parameters only: give it a prior (the "
            "robot's parameters) to realize full ones, or use --estimator log_cholesky or lmi."
        )
    return estimate.full


def urdf_source(robot: str | os.PathLike[str] | None) -> Path:
    """The URDF file of a robot source: the bundled arm's for None or its name, else a ``.urdf`` path.

    Raises:
        ConfigurationError: A robot name other than the bundled arm's (its URDF is not a file here).
    """
    if robot is None or str(robot) == PAPER_ROBOT:
        return bundled_urdf()
    path = Path(robot)
    if path.suffix.lower() != ".urdf":
        raise ConfigurationError(
            f"Writing a URDF needs the robot's URDF file; {str(robot)!r} is a name. Pass the path of "
            "its .urdf."
        )
    return path


def _number(value: float) -> str:
    return repr(float(value))


def write_urdf(
    source: str | os.PathLike[str] | None,
    estimate: Estimate | InertialParameters,
    path: str | os.PathLike[str],
) -> Path:
    """Write ``source``'s URDF with the identified inertias to ``path``.

    Args:
        source: The robot's URDF (:func:`urdf_source`).
        estimate: An estimate with full parameters, or the parameters themselves.
        path: The URDF file to write.

    Raises:
        IdentificationError: No full parameters, or a body with mass <= 0 (no URDF inertial).
        ModelLoadError: The source is not a URDF with the estimate's joints.
    """
    params = _parameters(estimate)
    file = urdf_source(source)
    try:
        tree = ElementTree.parse(file)
    except (ElementTree.ParseError, OSError) as e:
        raise ModelLoadError(f"Cannot read the URDF {str(file)!r}: {e}.") from e
    root = tree.getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    links = {link.get("name"): link for link in root.iter("link")}
    fixed_children: dict[str, list[str]] = {}
    for joint in joints.values():
        if joint.get("type") == "fixed":
            parent, child = joint.find("parent"), joint.find("child")
            if parent is not None and child is not None:
                fixed_children.setdefault(str(parent.get("link")), []).append(str(child.get("link")))
    for index, name in enumerate(params.joint_names):
        element = joints.get(name)
        child = None if element is None else element.find("child")
        if child is None or child.get("link") not in links:
            raise ModelLoadError(
                f"The URDF {str(file)!r} has no joint {name!r} with a child link; the parameters "
                f"are of the joints {list(params.joint_names)}."
            )
        link = links[str(child.get("link"))]
        body = params.bodies[index]
        mass = float(body[0])
        if not mass > 0.0:
            raise IdentificationError(
                f"Body of {name!r} has mass {mass!r} kg: a URDF needs mass > 0. Use a consistent "
                "estimate (--estimator log_cholesky or lmi)."
            )
        centre = body[1:4] / mass
        ixx, ixy, iyy, ixz, iyz, izz = body[4:]
        about_origin = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        about_centre = about_origin - mass * (centre @ centre * np.eye(3) - np.outer(centre, centre))
        for old in link.findall("inertial"):
            link.remove(old)
        inertial = ElementTree.SubElement(link, "inertial")
        ElementTree.SubElement(inertial, "origin", xyz=" ".join(map(_number, centre)), rpy="0 0 0")
        ElementTree.SubElement(inertial, "mass", value=_number(mass))
        ElementTree.SubElement(
            inertial,
            "inertia",
            ixx=_number(about_centre[0, 0]),
            ixy=_number(about_centre[0, 1]),
            ixz=_number(about_centre[0, 2]),
            iyy=_number(about_centre[1, 1]),
            iyz=_number(about_centre[1, 2]),
            izz=_number(about_centre[2, 2]),
        )
        pending = list(fixed_children.get(str(link.get("name")), []))
        while pending:  # links fixed to this one: Pinocchio merges them into the identified body
            merged = links.get(pending.pop())
            if merged is None:
                continue
            for old in merged.findall("inertial"):
                merged.remove(old)
            pending.extend(fixed_children.get(str(merged.get("name")), []))
    out = Path(path)
    tree.write(out, encoding="unicode", xml_declaration=True)
    return out


def write_nominal(
    estimate: Estimate | InertialParameters,
    path: str | os.PathLike[str],
    robot: str = "",
    provenance: dict[str, str] | None = None,
) -> Path:
    """Write the nominal model file of an estimate (its full parameters, friction included).

    Raises:
        IdentificationError: The estimate has no full parameters.
    """
    params = _parameters(estimate)
    method = "" if isinstance(estimate, InertialParameters) else estimate.method
    smoothing = None if isinstance(estimate, InertialParameters) else estimate.coulomb_smoothing
    return write_nominal_file(
        NominalFile(params, robot, method, smoothing, None, dict(provenance or {})), path
    )


def read_nominal(path: str | os.PathLike[str]) -> NominalFile:
    """Read a nominal model file (:func:`nnsmc_pin.model.nominal_file.read_nominal_file`)."""
    return read_nominal_file(path)
