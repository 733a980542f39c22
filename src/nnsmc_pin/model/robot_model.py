"""The robot model: a fixed-base Pinocchio model and the dynamics terms of eq. (1): M(q), C(q, v), G(q).

:class:`RobotModel` wraps a Pinocchio model. It serves both as the controller's *estimated* model
(the hatted terms of eq. 2) and as the starting point of the simulated plant; :meth:`with_payload` and
:meth:`perturbed` return new models and never modify the one they are called on. Loading one from a
URDF, a name or Table 1 is :mod:`nnsmc_pin.model.robot`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError, ModelStructureError
from nnsmc_pin.model.loading import check_fully_actuated
from nnsmc_pin.validation import check_scalar, finite_array

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass(frozen=True)
class PayloadAttachment:
    """A payload expressed in the joint that carries it.

    The payload of mass ``m`` is the inertia ``Inertia(m, lever, m inertia_per_kg)`` added to that
    joint's body.

    Attributes:
        joint: Index of the carrying joint.
        lever: Centre of mass in the joint frame [m]. Shape (3,).
        inertia_per_kg: Rotational inertia about the centre of mass per kg, in joint axes [m^2].
            Shape (3, 3).
    """

    joint: int
    lever: Vector
    inertia_per_kg: Matrix

    def loaded(self, body: pin.Inertia, mass: float) -> pin.Inertia:
        """The carrying body's inertia ``body`` with ``mass`` [kg] of payload; ``body`` at 0.

        The kernel's ``plant.hpp`` computes the same sum.
        """
        if mass == 0.0:
            return body
        return body + pin.Inertia(mass, self.lever, mass * self.inertia_per_kg)


class RobotModel:
    """A fixed-base, fully actuated robot: Pinocchio model plus end-effector frame.

    All methods take and return SI units: [rad] or [m] for ``q``, [rad/s] or [m/s] for ``v``,
    [N m] or [N] for torques. Every array is checked for shape and finiteness.

    Attributes:
        model: The Pinocchio model. Treat it as read-only.
        name: Robot name.
        ee_frame: Name of the end-effector frame.
        visual_model: Visual geometry for display, or None.
        home: A reference configuration (the SRDF's for example-robot-data robots). Shape (nq,).
    """

    def __init__(
        self,
        model: pin.Model,
        ee_frame: str | None = None,
        name: str | None = None,
        visual_model: pin.GeometryModel | None = None,
        home: ArrayLike | None = None,
    ):
        check_fully_actuated(model, f"Model {model.name!r}")
        self.model = model
        self.visual_model = visual_model
        self.home = pin.neutral(model) if home is None else finite_array(home, "home", (model.nq,))
        self.data = model.createData()
        self.name = name or model.name
        self.ee_frame = ee_frame or _last_body_frame(model)
        if not model.existFrame(self.ee_frame):
            frames = [frame.name for frame in model.frames]
            raise ModelStructureError(
                f"End-effector frame {self.ee_frame!r} is not in model {self.name!r}. "
                f"Choose one of {frames}."
            )
        self._ee_id = model.getFrameId(self.ee_frame)

    def __repr__(self) -> str:
        return f"RobotModel(name={self.name!r}, nv={self.nv}, ee_frame={self.ee_frame!r})"

    @property
    def nq(self) -> int:
        """Number of configuration variables."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Number of joints (degrees of freedom)."""
        return int(self.model.nv)

    @property
    def joint_names(self) -> list[str]:
        """Names of the actuated joints, in order."""
        return list(self.model.names)[1:]

    @property
    def total_mass(self) -> float:
        """Sum of the bodies' masses [kg]."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    def check_configuration(self, q: ArrayLike, name: str = "q") -> Vector:
        """Return ``q`` as an array after checking shape (nq,) and finiteness."""
        return finite_array(q, name, (self.nq,))

    def check_velocity(self, v: ArrayLike, name: str = "v") -> Vector:
        """Return ``v`` as an array after checking shape (nv,) and finiteness."""
        return finite_array(v, name, (self.nv,))

    def mass_matrix(self, q: ArrayLike) -> Matrix:
        """Joint-space inertia M(q) [kg m^2], full and symmetric (CRBA). Shape (nv, nv)."""
        return np.array(pin.crba(self.model, self.data, self.check_configuration(q)))

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> Matrix:
        """Coriolis matrix C(q, v) [kg m^2/s], Christoffel form: Mdot - 2C is skew. Shape (nv, nv)."""
        q, v = self.check_configuration(q), self.check_velocity(v)
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, q, v))

    def gravity(self, q: ArrayLike) -> Vector:
        """Generalized gravity G(q) [N m]. Shape (nv,)."""
        return np.array(
            pin.computeGeneralizedGravity(self.model, self.data, self.check_configuration(q))
        )

    def nonlinear_effects(self, q: ArrayLike, v: ArrayLike) -> Vector:
        """C(q, v) v + G(q) [N m]. Shape (nv,)."""
        q, v = self.check_configuration(q), self.check_velocity(v)
        return np.array(pin.nonLinearEffects(self.model, self.data, q, v))

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> Vector:
        """M(q) a + C(q, v) v + G(q) [N m] (RNEA). Shape (nv,)."""
        q, v = self.check_configuration(q), self.check_velocity(v)
        a = finite_array(a, "a", (self.nv,))
        return np.array(pin.rnea(self.model, self.data, q, v, a))

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> Vector:
        """Joint acceleration [rad/s^2] for torque ``tau`` (ABA, no friction). Shape (nv,)."""
        q, v = self.check_configuration(q), self.check_velocity(v)
        tau = finite_array(tau, "tau", (self.nv,))
        return np.array(pin.aba(self.model, self.data, q, v, tau))

    def frame_placements(self, q: ArrayLike) -> dict[str, Matrix]:
        """World placement of every frame, as 4x4 homogeneous matrices, keyed by frame name."""
        pin.framesForwardKinematics(self.model, self.data, self.check_configuration(q))
        return {
            frame.name: self.data.oMf[i].homogeneous.copy() for i, frame in enumerate(self.model.frames)
        }

    def ee_placement(self, q: ArrayLike) -> Matrix:
        """World placement of the end-effector frame, 4x4 homogeneous matrix."""
        q = self.check_configuration(q)
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self._ee_id).homogeneous.copy()

    def ee_position(self, q: ArrayLike) -> Vector:
        """World position of the end effector [m]. Shape (3,)."""
        return self.ee_placement(q)[:3, 3]

    def ee_jacobian(self, q: ArrayLike) -> Matrix:
        """End-effector Jacobian in the world-aligned frame at the end effector. Shape (6, nv).

        Rows are linear velocity [m/s] then angular velocity [rad/s].
        """
        q = self.check_configuration(q)
        return np.array(
            pin.computeFrameJacobian(
                self.model, self.data, q, self._ee_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
        )

    def with_payload(
        self,
        mass: float,
        offset: ArrayLike = (0.0, 0.0, 0.0),
        frame: str | None = None,
        inertia: ArrayLike | None = None,
    ) -> RobotModel:
        """Return a new model with a payload rigidly attached to a frame.

        Args:
            mass: Payload mass [kg], >= 0.
            offset: The payload's centre of mass in the frame [m]. Shape (3,).
            frame: Frame the payload is attached to; the end effector by default.
            inertia: Rotational inertia about the centre of mass, in the frame's axes, per kg of
                payload [m^2]; a point mass when None. Shape (3, 3).

        Returns:
            A new :class:`RobotModel`. This model is left unchanged.
        """
        mass = check_scalar(mass, "Payload mass", minimum=0.0, unit="kg", what="a number >= 0")
        attachment = self.payload_attachment(offset, frame, inertia)
        model = self.model.copy()
        model.inertias[attachment.joint] = attachment.loaded(model.inertias[attachment.joint], mass)
        return self._derived(model)

    def payload_attachment(
        self,
        offset: ArrayLike = (0.0, 0.0, 0.0),
        frame: str | None = None,
        inertia: ArrayLike | None = None,
    ) -> PayloadAttachment:
        """Where a payload sits, expressed in the joint that carries it; see :meth:`with_payload`.

        Raises:
            ModelStructureError: ``frame`` is not in the model.
            ConfigurationError: A bad offset or inertia.
        """
        frame = frame or self.ee_frame
        if not self.model.existFrame(frame):
            raise ModelStructureError(
                f"Frame {frame!r} is not in model {self.name!r}; frames: "
                f"{[f.name for f in self.model.frames]}."
            )
        offset = finite_array(offset, "payload offset", (3,))
        per_kg = (
            np.zeros((3, 3)) if inertia is None else finite_array(inertia, "payload inertia", (3, 3))
        )
        if not np.allclose(per_kg, per_kg.T, rtol=0.0, atol=1e-12) or np.any(
            np.linalg.eigvalsh(per_kg) < -1e-12
        ):
            raise ConfigurationError(
                f"The payload inertia must be symmetric positive semi-definite [kg m^2], got "
                f"{per_kg.tolist()}."
            )
        attach = self.model.frames[self.model.getFrameId(frame)]
        rotation = attach.placement.rotation
        return PayloadAttachment(
            joint=int(attach.parentJoint),
            lever=np.asarray(attach.placement.act(offset), dtype=float),
            inertia_per_kg=rotation @ per_kg @ rotation.T,
        )

    def perturbed(
        self,
        mass_scale: ArrayLike = 1.0,
        length_scale: ArrayLike = 1.0,
    ) -> RobotModel:
        """Return a new model with scaled masses and link lengths, for robustness studies.

        Args:
            mass_scale: Factor on each body's mass and rotational inertia; one number, or one per
                joint (body ``i`` is the body moved by joint ``i``). Shape () or (nv,).
            length_scale: Factor on each joint's placement offset from its parent and on the center
                of mass of the body it moves, with rotational inertia scaled by its square. Shape ()
                or (nv,).

        Returns:
            A new :class:`RobotModel`; frames (the end effector included) move with their joints'
            length scale. This model is left unchanged.
        """
        masses = self._per_joint(mass_scale, "mass_scale")
        lengths = self._per_joint(length_scale, "length_scale")
        model = self.model.copy()
        for joint in range(1, model.njoints):
            inertia = model.inertias[joint]
            mass_k, length_k = masses[joint - 1], lengths[joint - 1]
            model.inertias[joint] = pin.Inertia(
                inertia.mass * mass_k,
                inertia.lever * length_k,
                inertia.inertia * mass_k * length_k**2,
            )
            placement = model.jointPlacements[joint]
            model.jointPlacements[joint] = pin.SE3(placement.rotation, placement.translation * length_k)
        for frame in model.frames:
            if frame.parentJoint > 0:
                frame.placement = pin.SE3(
                    frame.placement.rotation,
                    frame.placement.translation * lengths[frame.parentJoint - 1],
                )
        return self._derived(model)

    def _derived(self, model: pin.Model) -> RobotModel:
        return RobotModel(model, self.ee_frame, self.name, self.visual_model, self.home)

    def _per_joint(self, scale: ArrayLike, name: str) -> Vector:
        values = np.broadcast_to(finite_array(scale, name), (self.nv,)).astype(float)
        if np.any(values <= 0.0):
            raise ConfigurationError(f"{name} must be positive (a factor, 1 = nominal), got {values}.")
        return values


def _last_body_frame(model: pin.Model) -> str:
    bodies = [frame.name for frame in model.frames if frame.type == pin.FrameType.BODY]
    return bodies[-1]
