"""Build Pinocchio models from URDF files, with errors in the library's own words."""

from __future__ import annotations

import contextlib
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TypeVar

import pinocchio as pin

from nnsmc_pin.exceptions import (
    ModelLoadError,
    ModelStructureError,
    RobotSourceError,
    UrdfNotFoundError,
)

T = TypeVar("T")


@contextlib.contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """Capture what C++ code (urdfdom) writes to file descriptor 2 while the block runs."""
    captured: list[str] = []
    with tempfile.TemporaryFile(mode="w+b") as sink:
        saved = os.dup(2)
        os.dup2(sink.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            captured.append(sink.read().decode(errors="replace").strip())


def _check_xml(text: str, origin: str) -> None:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise ModelLoadError(
            f"{origin} is not well-formed XML ({e}). Fix the XML syntax at that position."
        ) from e
    if root.tag != "robot":
        raise ModelLoadError(
            f"{origin} has root element <{root.tag}>, not <robot>: it is not a URDF document."
        )
    if root.find("link") is None:
        raise ModelLoadError(f"{origin} has no <link> element. A URDF needs at least one link.")


def robot_source(source: object) -> Path | str:
    """Tell a URDF path from a robot name, by the ``.urdf`` suffix alone.

    Whatever exists on disk never changes the answer: ``"ur5"`` is the robot ur5 even where a
    folder ``ur5`` exists, and a URDF file is only ever given by a path ending in ``.urdf``.

    Args:
        source: A robot name such as ``"ur5"`` (a ``str``), or a path ending in ``.urdf``
            (``str`` or ``os.PathLike``).

    Returns:
        The path, as a :class:`~pathlib.Path`, or the name, as a ``str``.

    Raises:
        RobotSourceError: ``source`` is not a ``str`` or path, is empty, or is a path that does
            not end in ``.urdf``.
    """
    if not isinstance(source, (str, os.PathLike)):
        raise RobotSourceError(
            f"A robot is a name such as 'ur5' or the path of a .urdf file, got {source!r} of type "
            f"{type(source).__name__}."
        )
    text = os.fspath(source)
    if not isinstance(text, str):
        text = os.fsdecode(text)
    if text.lower().endswith(".urdf"):
        return Path(text)
    if isinstance(source, os.PathLike) or not text.strip() or "/" in text or os.sep in text:
        raise RobotSourceError(
            f"Robot {text!r} is neither a robot name (such as 'ur5', without a folder) nor a path "
            "ending in .urdf. Pass a URDF file by a path ending in .urdf (rename it if needed)."
        )
    return text


def build_model_from_urdf(path: str | os.PathLike[str]) -> pin.Model:
    """Load a fixed-base URDF file into a Pinocchio model.

    Args:
        path: URDF file.

    Raises:
        UrdfNotFoundError: The file does not exist.
        ModelLoadError: The file is not a valid URDF.
    """
    path = Path(path)
    if not path.is_file():
        raise UrdfNotFoundError(
            f"No URDF file at {str(path)!r}. Pass an existing .urdf path, or call load_robot() "
            "without arguments for the bundled 3-DOF manipulator."
        )
    text = path.read_text(encoding="utf-8", errors="replace")
    _check_xml(text, f"URDF file {str(path)!r}")
    return _build(lambda: pin.buildModelFromUrdf(str(path)), f"URDF file {str(path)!r}")


def build_model_from_xml(text: str) -> pin.Model:
    """Load a fixed-base URDF document given as a string into a Pinocchio model."""
    _check_xml(text, "The URDF text")
    return _build(lambda: pin.buildModelFromXML(text), "The URDF text")


def _quietly(call: Callable[[], T], failure_message: Callable[[str], str]) -> T:
    """Run a Pinocchio parser, re-raising its failure as :class:`ModelLoadError`.

    urdfdom reports errors on the C++ standard error, not in the exception: that text is captured
    and handed to ``failure_message``, which words the error.
    """
    with _captured_stderr() as messages:
        try:
            result = call()
        except (ValueError, RuntimeError) as e:
            failure: Exception | None = e
        else:
            failure = None
    if failure is not None:
        detail = messages[0].replace("\n", " ") if messages and messages[0] else str(failure)
        raise ModelLoadError(failure_message(detail)) from failure
    return result


def _build(build: Callable[[], pin.Model], origin: str) -> pin.Model:
    model = _quietly(
        build,
        lambda detail: (
            f"{origin} is not a valid URDF model: {detail}. Check it with `check_urdf` "
            "or yourdfpy's URDF.load(...).validate()."
        ),
    )
    check_fully_actuated(model, origin)
    return model


def check_fully_actuated(model: pin.Model, origin: str = "The model") -> None:
    """Check that a model is fixed-base with one actuated degree of freedom per joint.

    Raises:
        ModelStructureError: The model has no joints, or a joint with ``nq != nv`` (a free-flyer,
            spherical or continuous joint).
    """
    if model.nv == 0:
        raise ModelStructureError(
            f"{origin} has no movable joint (nv=0). The controllers need at least one revolute "
            "or prismatic joint."
        )
    for joint_id in range(1, model.njoints):
        joint = model.joints[joint_id]
        if joint.nq != 1 or joint.nv != 1:
            raise ModelStructureError(
                f"{origin}: joint {model.names[joint_id]!r} is of type {joint.shortname()} with "
                f"nq={joint.nq}, nv={joint.nv}. nnsmc-pin supports fixed-base arms with 1-DoF "
                "revolute or prismatic joints; replace continuous joints by revolute ones with "
                "limits, and load floating robots without their free-flyer."
            )


def build_visual_model(
    model: pin.Model, path: str | os.PathLike[str], package_dirs: Sequence[str] = ()
) -> pin.GeometryModel:
    """Build the visual geometry of a URDF file, checking that every mesh exists.

    Args:
        model: The model built from the same file.
        path: URDF file.
        package_dirs: Folders that ``package://`` paths resolve against; by default the folders
            above the file.

    Raises:
        ModelLoadError: A mesh file is missing or cannot be resolved.
    """
    path = Path(path)
    dirs = list(package_dirs) or [str(parent) for parent in path.parents][:4]
    visual = _quietly(
        lambda: pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.VISUAL, package_dirs=dirs),
        lambda detail: (
            f"The visual geometry of {str(path)!r} could not be loaded: {detail}. A "
            f"package:// mesh path must resolve against package_dirs (tried {dirs}); pass the folder "
            "that holds the package."
        ),
    )
    check_meshes(visual, str(path))
    return visual


def check_meshes(visual: pin.GeometryModel, origin: str) -> None:
    """Raise :class:`ModelLoadError` if a mesh file of the visual geometry is missing."""
    missing = [
        f"{geometry.name}: {geometry.meshPath}"
        for geometry in visual.geometryObjects
        if geometry.meshPath
        and not Path(geometry.meshPath).is_file()
        and geometry.meshPath not in ("BOX", "SPHERE", "CYLINDER", "CAPSULE")
    ]
    if missing:
        raise ModelLoadError(
            f"{origin}: {len(missing)} visual mesh file(s) are missing: {missing}. Install the "
            "robot's description package or fix the mesh paths; nnsmc-pin never shows a blank robot."
        )
