"""A robot's inertial and friction parameters as one vector, and whether they are physically consistent.

Per body, Pinocchio's ten dynamic parameters, in its order, with the inertia about the joint
frame's origin (``pin.Inertia.toDynamicParameters``)::

    [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]

then, per joint when friction is included, the viscous and the Coulomb coefficient. A body's
parameters are physically consistent (Wensing, Kim and Slotine 2017) when its pseudo-inertia
``J = [[Sigma, h], [h^T, m]]``, ``Sigma = tr(I)/2 1 - I``, ``h = m c``, is positive semi-definite:
then the mass is positive and the rotational inertia about the centre of mass satisfies the
triangle inequalities. A point mass (the paper's links) lies on that boundary.

This is a model-level module (it needs no simulation), so that a scenario's ``[nominal] model``
file (:mod:`.nominal_file`) can be read beneath the identification layer, which re-exports it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError, ModelStructureError
from nnsmc_pin.model.robot_model import RobotModel
from nnsmc_pin.validation import finite_array

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

PARAMETERS_PER_BODY = 10
"""Dynamic parameters per body."""

BODY_PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
"""Names of a body's dynamic parameters, in Pinocchio's order."""

FRICTION_PARAMETER_NAMES = ("viscous", "coulomb")
"""Names of a joint's friction parameters, in the vector's order."""

CONSISTENCY_TOLERANCE = 1e-9
"""Default relative tolerance of :func:`consistency`, on a body's largest pseudo-inertia eigenvalue."""


@dataclass(frozen=True)
class FrictionParameters:
    """Joint friction ``tau_f = f_v v + f_c s(v)`` per joint.

    Attributes:
        viscous: ``f_v`` [N m s/rad]. Shape (nv,).
        coulomb: ``f_c`` [N m]. Shape (nv,).
    """

    viscous: Vector
    coulomb: Vector

    def __post_init__(self) -> None:
        viscous = finite_array(self.viscous, "viscous friction").astype(float).reshape(-1)
        coulomb = finite_array(self.coulomb, "Coulomb friction").astype(float).reshape(-1)
        if viscous.shape != coulomb.shape:
            raise ConfigurationError(
                f"Viscous and Coulomb friction need one entry per joint each, got "
                f"{viscous.tolist()} and {coulomb.tolist()}."
            )
        object.__setattr__(self, "viscous", viscous)
        object.__setattr__(self, "coulomb", coulomb)

    def vector(self) -> Vector:
        """``[f_v1, f_c1, f_v2, f_c2, ...]``. Shape (2 nv,)."""
        return np.column_stack((self.viscous, self.coulomb)).reshape(-1)


@dataclass(frozen=True)
class InertialParameters:
    """The dynamic parameters of a robot's bodies, and optionally its joint friction.

    Attributes:
        bodies: One row of :data:`BODY_PARAMETER_NAMES` per body (body ``i`` is moved by joint
            ``i``), SI units, inertia about the joint frame. Shape (nb, 10).
        joint_names: The joints moving the bodies, in order. Length nb.
        friction: Joint friction, or None when not part of the parameters.
    """

    bodies: Matrix
    joint_names: tuple[str, ...]
    friction: FrictionParameters | None = field(default=None)

    def __post_init__(self) -> None:
        bodies = finite_array(self.bodies, "inertial parameters").astype(float)
        names = tuple(self.joint_names)
        if bodies.ndim != 2 or bodies.shape != (len(names), PARAMETERS_PER_BODY):
            raise ConfigurationError(
                f"Inertial parameters need one row of {PARAMETERS_PER_BODY} per joint "
                f"{list(names)}, got shape {bodies.shape}."
            )
        if self.friction is not None and self.friction.viscous.shape != (len(names),):
            raise ConfigurationError(
                f"Friction needs one entry per joint {list(names)}, got "
                f"{self.friction.viscous.tolist()}."
            )
        object.__setattr__(self, "bodies", bodies)
        object.__setattr__(self, "joint_names", names)

    @classmethod
    def from_robot(
        cls, robot: RobotModel, friction: FrictionParameters | None = None
    ) -> InertialParameters:
        """The parameters of ``robot``'s bodies, with ``friction`` if given."""
        model = robot.model
        bodies = np.array(
            [np.asarray(model.inertias[j].toDynamicParameters()) for j in range(1, model.njoints)]
        )
        return cls(bodies, tuple(robot.joint_names), friction)

    @classmethod
    def from_vector(
        cls, vector: ArrayLike, joint_names: tuple[str, ...] | list[str], friction: bool
    ) -> InertialParameters:
        """The parameters of :meth:`vector`'s layout.

        Raises:
            ConfigurationError: The vector's length is not ``10 nb`` (``12 nb`` with friction).
        """
        names = tuple(joint_names)
        size = len(names) * (PARAMETERS_PER_BODY + (2 if friction else 0))
        values = finite_array(vector, "parameter vector").astype(float).reshape(-1)
        if values.size != size:
            raise ConfigurationError(
                f"A parameter vector of {len(names)} bodies{' with friction' if friction else ''} "
                f"has {size} entries, got {values.size}."
            )
        inertial = values[: len(names) * PARAMETERS_PER_BODY].reshape(len(names), PARAMETERS_PER_BODY)
        rest = values[len(names) * PARAMETERS_PER_BODY :].reshape(-1, 2)
        joint_friction = FrictionParameters(rest[:, 0], rest[:, 1]) if friction else None
        return cls(inertial, names, joint_friction)

    @property
    def nb(self) -> int:
        """Number of bodies."""
        return len(self.joint_names)

    def vector(self) -> Vector:
        """The bodies' rows, then the friction pairs if any. Shape (10 nb,) or (12 nb,)."""
        inertial = self.bodies.reshape(-1)
        if self.friction is None:
            return inertial.copy()
        return np.concatenate((inertial, self.friction.vector()))

    def names(self) -> list[str]:
        """Each entry of :meth:`vector` as ``JOINT.NAME``, e.g. ``joint2.mcx``, ``joint1.coulomb``."""
        names = [f"{joint}.{name}" for joint in self.joint_names for name in BODY_PARAMETER_NAMES]
        if self.friction is not None:
            names += [
                f"{joint}.{name}" for joint in self.joint_names for name in FRICTION_PARAMETER_NAMES
            ]
        return names

    def inertia(self, body: int) -> pin.Inertia:
        """Body ``body``'s (0-based) Pinocchio inertia."""
        return pin.Inertia.FromDynamicParameters(self.bodies[body].copy())

    def apply(self, robot: RobotModel) -> RobotModel:
        """A new robot: ``robot`` with these bodies' inertias. Friction is not a model field.

        Raises:
            ModelStructureError: ``robot``'s joints are not :attr:`joint_names`.
        """
        if tuple(robot.joint_names) != self.joint_names:
            raise ModelStructureError(
                f"These parameters are of the joints {list(self.joint_names)}; robot "
                f"{robot.name!r} has {robot.joint_names}. Use the robot they were identified on."
            )
        model = robot.model.copy()
        for body in range(self.nb):
            model.inertias[body + 1] = self.inertia(body)
        return RobotModel(model, robot.ee_frame, robot.name, robot.visual_model, robot.home)


def pseudo_inertia(body: ArrayLike) -> Matrix:
    """The 4x4 pseudo-inertia ``[[tr(I)/2 1 - I, h], [h^T, m]]`` of one body's ten parameters.

    Linear in the parameters; equal to ``pin.PseudoInertia.FromDynamicParameters(...).toMatrix()``.
    """
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = np.asarray(body, dtype=float)
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    matrix = np.empty((4, 4))
    matrix[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    matrix[:3, 3] = matrix[3, :3] = (hx, hy, hz)
    matrix[3, 3] = m
    return matrix


@dataclass(frozen=True)
class BodyConsistency:
    """Whether one body's parameters are physically realizable.

    Attributes:
        joint: The joint moving the body.
        mass: ``m`` [kg].
        min_eigenvalue: Smallest eigenvalue of the pseudo-inertia [kg m^2 or kg].
        max_eigenvalue: Largest one.
        triangle_margin: ``min(l_i + l_j - l_k)`` over the principal moments about the centre of
            mass [kg m^2]; >= 0 when the triangle inequalities hold. NaN when ``m <= 0``.
        tolerance: Relative tolerance the checks used, on ``max_eigenvalue``.
    """

    joint: str
    mass: float
    min_eigenvalue: float
    max_eigenvalue: float
    triangle_margin: float
    tolerance: float

    @property
    def positive_definite(self) -> bool:
        """Whether the pseudo-inertia is positive definite (strictly inside the consistent set)."""
        return self.min_eigenvalue > self.tolerance * abs(self.max_eigenvalue)

    @property
    def consistent(self) -> bool:
        """Mass > 0, pseudo-inertia positive semi-definite and triangle inequalities, to tolerance."""
        slack = self.tolerance * abs(self.max_eigenvalue)
        return (
            self.mass > 0.0
            and self.min_eigenvalue >= -slack
            and bool(np.isfinite(self.triangle_margin))
            and self.triangle_margin >= -slack
        )


@dataclass(frozen=True)
class ConsistencyReport:
    """The physical consistency of every body of a parameter set.

    Attributes:
        bodies: One entry per body.
    """

    bodies: tuple[BodyConsistency, ...]

    @property
    def consistent(self) -> bool:
        """Whether every body is consistent (positive semi-definite pseudo-inertia)."""
        return all(body.consistent for body in self.bodies)

    @property
    def positive_definite(self) -> bool:
        """Whether every body's pseudo-inertia is positive definite."""
        return all(body.positive_definite for body in self.bodies)

    @property
    def min_eigenvalue(self) -> float:
        """The smallest pseudo-inertia eigenvalue over the bodies."""
        return min(body.min_eigenvalue for body in self.bodies)

    def lines(self) -> list[str]:
        """One line per body, for a report."""
        return [
            f"{b.joint}: m = {b.mass:.6g} kg, pseudo-inertia eigenvalues in "
            f"[{b.min_eigenvalue:.3g}, {b.max_eigenvalue:.3g}], triangle margin "
            f"{b.triangle_margin:.3g} kg m^2: "
            + ("consistent" if b.consistent else "NOT consistent")
            + (", positive definite" if b.positive_definite else "")
            for b in self.bodies
        ]


def consistency(
    params: InertialParameters, tolerance: float = CONSISTENCY_TOLERANCE
) -> ConsistencyReport:
    """Check each body: mass > 0, pseudo-inertia eigenvalues, triangle inequalities.

    Args:
        params: The parameters.
        tolerance: Relative tolerance on each body's largest pseudo-inertia eigenvalue, so that a
            point mass (eigenvalues 0, 0, 0, m up to rounding) counts as consistent.
    """
    reports = []
    for joint, body in zip(params.joint_names, params.bodies, strict=True):
        eigenvalues = np.linalg.eigvalsh(pseudo_inertia(body))
        mass = float(body[0])
        margin = float("nan")
        if mass > 0.0:
            c = body[1:4] / mass
            ixx, ixy, iyy, ixz, iyz, izz = body[4:]
            about_origin = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            about_com = about_origin - mass * (c @ c * np.eye(3) - np.outer(c, c))
            moments = np.linalg.eigvalsh(about_com)
            margin = float(min(moments[0] + moments[1] - moments[2], moments[0]))
        reports.append(
            BodyConsistency(
                joint,
                mass,
                float(eigenvalues[0]),
                float(eigenvalues[-1]),
                margin,
                tolerance,
            )
        )
    return ConsistencyReport(tuple(reports))
