"""How many frames an animation may have, and how large its HTML file will be, known before it is built.

Measured on meshcat 0.3 (the 3-DOF arm, 12 visual geometries, and the UR5, 7 meshes): each frame
of each animated arm adds about 130 bytes per node (a visual geometry, or the payload sphere) to
the file and takes about 1 ms to build; each arm embeds its meshes, base64-encoded, at about 2.7
times their size on disk; the viewer's page itself is about 0.9 MB. Building holds about 8 times
the frames' share of the file in memory (meshcat's Python objects of each keyframe).

Why :data:`MAX_ANIMATION_FRAMES` is 10,000 frames per arm: that is 40 s of motion at 250 frames
per second, above any display's refresh rate (60 to 240 Hz), so more frames are never seen; it
bounds the building at about 10 s per arm and the frames' share of the file at about 16 MB per arm
of the 3-DOF arm.
"""

from __future__ import annotations

import math
import os

from nnsmc_pin.model.robot import RobotModel

MAX_ANIMATION_FRAMES = 10_000
"""Most frames an animation may have (per arm); see the module docstring."""

BYTES_PER_NODE_FRAME = 130
"""HTML bytes of one node (visual geometry or payload) of one arm in one frame."""

PAGE_BYTES = 900_000
"""HTML bytes of meshcat's viewer page, whatever the scene."""

MESH_FACTOR = 2.7
"""HTML bytes per byte of an arm's mesh files (base64 in the scene's messages)."""

SECONDS_PER_ARM_FRAME = 1e-3
"""Time to build one frame of one arm [s]."""

MEMORY_FACTOR = 8
"""Bytes of memory held while building, per byte of the frames' share of the file."""


def animation_frames(end: float, fps: float) -> int:
    """Frames ``t = 0, 1/fps, ...`` of an animation of ``[0, end]`` [s], end included."""
    return math.floor(min(end * fps, 1e300) + 0.5) + 1  # an --fps of 1e308 overflows to inf


def _mesh_bytes(robot: RobotModel) -> int:
    if robot.visual_model is None:
        return 0
    paths = {geometry.meshPath for geometry in robot.visual_model.geometryObjects}
    return sum(os.path.getsize(path) for path in paths if os.path.isfile(path))


def estimate_animation_bytes(robot: RobotModel, frames: int, arms: int) -> tuple[int, int]:
    """The estimated size of the HTML file and the memory its building needs [bytes].

    Args:
        robot: The robot shown.
        frames: Frames of the animation, see :func:`animation_frames`.
        arms: Arms animated: one per controller, twice that with ghosts of the reference.

    Returns:
        ``(file, memory)``.
    """
    nodes = (0 if robot.visual_model is None else robot.visual_model.ngeoms) + 1
    frame_bytes = frames * arms * nodes * BYTES_PER_NODE_FRAME
    file = PAGE_BYTES + int(arms * MESH_FACTOR * _mesh_bytes(robot)) + frame_bytes
    return file, file + MEMORY_FACTOR * frame_bytes
