"""A thin layer over ``pinocchio.visualize.MeshcatVisualizer``.

:class:`MeshcatScene` shows one or several copies of a robot in one meshcat viewer: a configuration,
a simulated run, or several runs side by side (one colored arm per controller, with a translucent
ghost on the reference), with end-effector paths and the payload. :func:`animation_html` packs such
an animation into a self-contained HTML file that plays offline in any browser.

An arm's motion and its color are an :class:`~.arm_track.ArmTrack` (:mod:`.arm_track`). The meshcat
server binds to 127.0.0.1 only (meshcat's default, which this package never changes); the one a
scene starts is a child that dies with its parent, even after ``kill -9``
(:func:`~.meshcat_server.local_viewer`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError, ModelLoadError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.validation import check_scalar
from nnsmc_pin.visualization.animation_size import MAX_ANIMATION_FRAMES, animation_frames
from nnsmc_pin.visualization.arm_track import (
    CONTROLLER_COLORS,
    PAYLOAD_COLOR,
    REFERENCE_COLOR,
    ArmTrack,
    Color,
)
from nnsmc_pin.visualization.meshcat_server import import_meshcat, local_viewer


class MeshcatScene:
    """Copies of one robot in a meshcat viewer.

    Args:
        robot: The robot; its visual geometry is shown.
        viewer: A ``meshcat.Visualizer``; by default a new one, whose server listens on 127.0.0.1.
    """

    def __init__(self, robot: RobotModel, viewer=None):  # type: ignore[no-untyped-def]
        meshcat, visualizer_cls = import_meshcat()
        if robot.visual_model is None:
            raise ModelLoadError(
                f"Robot {robot.name!r} has no visual geometry. Load it with load_robot(), which "
                "builds it from the URDF."
            )
        self._meshcat = meshcat
        self._visualizer_cls = visualizer_cls
        self.robot = robot
        if viewer is None:
            viewer = local_viewer(meshcat)
        self.viewer = viewer
        self._arms: dict[str, object] = {}
        self.viewer["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
        self.viewer["/Background"].set_property("bottom_color", [0.85, 0.87, 0.9])
        self.set_camera(target=robot.ee_position(robot.home) * 0.5, distance=1.2)

    def set_camera(self, target: ArrayLike, distance: float, azimuth: float = -1.9) -> None:
        """Aim the camera at a world point [m] from ``distance`` [m], 25 deg above the horizon."""
        target = np.asarray(target, dtype=float)
        elevation = np.deg2rad(25.0)
        offset = distance * np.array(
            [np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)]
        )
        camera = np.eye(4)
        camera[:3, 3] = target
        self.viewer["/Cameras/default"].set_transform(camera)
        # meshcat's camera is y-up inside the z-up world: its local position is (x, z, -y).
        self.viewer["/Cameras/default/rotated/<object>"].set_property(
            "position", [offset[0], offset[2], -offset[1]]
        )

    def url(self) -> str:
        """URL of the viewer, for a browser on this machine."""
        return str(self.viewer.url())

    def add_arm(self, name: str, color: Color | None = None, base: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Add a copy of the robot under ``name``, its base at world point ``base`` [m].

        Args:
            name: Node name of the arm.
            color: RGBA color of the whole arm, or None for the URDF's own colors.
            base: Where the arm's base stands [m]; side-by-side arms stand apart. Shape (3,).
        """
        if name in self._arms:
            raise ConfigurationError(f"The scene already has an arm named {name!r}.")
        arm = self._visualizer_cls(self.robot.model, self.robot.visual_model, self.robot.visual_model)
        arm.initViewer(viewer=self.viewer)
        arm.loadViewerModel(rootNodeName=name, visual_color=None if color is None else list(color))
        placement = np.eye(4)
        placement[:3, 3] = np.asarray(base, dtype=float)
        self.viewer[name].set_transform(placement)  # the arm's geometry nodes are relative to it
        self._arms[name] = arm

    def show(self, q: ArrayLike, name: str | None = None) -> None:
        """Place an arm (the first one by default; added if the scene is empty) at ``q`` [rad]."""
        if not self._arms:
            self.add_arm(name or self.robot.name)
        arm = self._arms[name or next(iter(self._arms))]
        arm.display(self.robot.check_configuration(q))  # type: ignore[attr-defined]

    def draw_path(self, name: str, points: ArrayLike, color: Color, arm: str | None = None) -> None:
        """Draw a polyline through points [m], in the frame of ``arm``'s base. Shape (N, 3)."""
        geometry = self._meshcat.geometry
        points = np.asarray(points, dtype=np.float32)
        line = geometry.Line(
            geometry.PointsGeometry(points.T), geometry.LineBasicMaterial(color=_hex(color))
        )
        node = self.viewer[arm] if arm is not None else self.viewer
        node["paths"][name].set_object(line)

    def animate(
        self,
        tracks: Sequence[ArmTrack],
        fps: float = 10.0,
        reference: ArmTrack | None = None,
        spacing: float = 0.8,
        ghosts: bool = False,
    ) -> int:
        """Animate several arms side by side on a common clock.

        Args:
            tracks: Arms to animate, one per controller; each stands ``spacing`` apart along y.
            fps: Frames per second of the animation [1/s].
            reference: The reference motion. Its end-effector path is drawn beside each arm's own
                path, and with ``ghosts`` a translucent arm follows it at each arm's base.
            spacing: Distance between the arms' bases [m].
            ghosts: Whether to draw the reference as ghost arms (grows the file).

        Returns:
            The number of animation frames.

        Raises:
            ConfigurationError: No track, or more than
                :data:`~nnsmc_pin.visualization.animation_size.MAX_ANIMATION_FRAMES` frames.
        """
        fps = check_scalar(fps, "fps", positive=True, unit="1/s", what="positive")
        if not tracks:
            raise ConfigurationError("animate needs at least one ArmTrack.")
        end = float(min(track.t[-1] for track in tracks))
        frames = animation_frames(end, fps)
        if frames > MAX_ANIMATION_FRAMES:
            raise ConfigurationError(
                f"fps = {fps:g} over {end:g} s makes {frames:,} frames, more than the "
                f"{MAX_ANIMATION_FRAMES:,} an animation may have; use fps <= "
                f"{(MAX_ANIMATION_FRAMES - 1) / end:.4g} or animate a shorter run."
            )
        times = np.arange(frames) / fps
        geometry = self._meshcat.geometry
        animated: list[tuple[str, ArmTrack, NDArray[np.float64]]] = []
        ref_q = None if reference is None else reference.sampled(times)
        for slot, track in enumerate(tracks):
            base = (0.0, (slot - (len(tracks) - 1) / 2) * spacing, 0.0)
            self.add_arm(track.name, track.color, base)
            q = track.sampled(times)
            animated.append((track.name, track, q))
            color = track.color or CONTROLLER_COLORS["smc"]
            self.draw_path("actual", [self.robot.ee_position(x) for x in q], color, track.name)
            if reference is not None and ref_q is not None:
                ref_path = [self.robot.ee_position(x) for x in ref_q]
                self.draw_path("reference", ref_path, (0.3, 0.3, 0.3, 1.0), track.name)
                if ghosts:
                    ghost = f"{track.name}_reference"
                    self.add_arm(ghost, REFERENCE_COLOR, base)
                    animated.append((ghost, ArmTrack(ghost, reference.t, reference.q), ref_q))
            if track.payload_mass is not None and np.any(track.payload_mass > 0):
                self.viewer[track.name]["payload"].set_object(
                    geometry.Sphere(0.05), geometry.MeshLambertMaterial(color=_hex(PAYLOAD_COLOR))
                )
        width = spacing * (len(tracks) - 1)
        self.set_camera(target=(0.25, 0.0, 0.3), distance=0.8 + 0.65 * width)
        animation = self._meshcat.animation.Animation(default_framerate=fps)
        for index, time in enumerate(times):
            with animation.at_frame(self.viewer, index) as frame:
                for name, track, q in animated:
                    arm = self._arms[name]
                    live_viewer = arm.viewer  # type: ignore[attr-defined]
                    arm.viewer = frame  # type: ignore[attr-defined]
                    try:
                        arm.display(q[index])  # type: ignore[attr-defined]
                    finally:
                        arm.viewer = live_viewer  # type: ignore[attr-defined]
                    if track.payload_mass is not None and np.any(track.payload_mass > 0):
                        payload = frame[name]["payload"]
                        payload.set_transform(self.robot.ee_placement(q[index]))
                        # Animation tracks carry no scale in the transform: a scale track hides
                        # the payload until it is attached.
                        attached = track.payload_at(np.array([time]))[0] > 0.0
                        payload.set_property("scale", "vector3", [1.0 if attached else 1e-3] * 3)
        self.viewer.set_animation(animation, play=True, repetitions=1)
        return len(times)

    def static_html(self) -> str:
        """The scene, animation included, as one self-contained HTML document."""
        return str(self.viewer.static_html())

    def close(self) -> None:
        """Stop the meshcat server this scene started."""
        process = getattr(self.viewer.window, "server_proc", None)
        if process is not None:
            process.kill()
            process.wait()


def _hex(color: Color) -> int:
    r, g, b = (int(round(255 * c)) for c in color[:3])
    return (r << 16) + (g << 8) + b


def animation_html(
    robot: RobotModel,
    tracks: Sequence[ArmTrack],
    fps: float = 10.0,
    reference: ArmTrack | None = None,
    ghosts: bool = False,
) -> str:
    """Render arms side by side into a self-contained HTML animation (meshcat's static HTML).

    Args:
        robot: The robot shown.
        tracks: Arms to animate, on a common clock.
        fps: Frames per second [1/s]; the file grows linearly with it.
        reference: The reference motion, drawn as paths (and ghosts).
        ghosts: Whether to draw the reference as translucent ghost arms.

    Returns:
        The HTML document. It needs no server and no network.
    """
    scene = MeshcatScene(robot)
    try:
        scene.animate(tracks, fps, reference=reference, ghosts=ghosts)
        return scene.static_html()
    finally:
        scene.close()
