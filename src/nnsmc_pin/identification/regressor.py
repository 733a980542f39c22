"""The identification regressor: joint torques linear in the parameters, ``tau = W(q, v, a) pi``.

The inertial columns are Pinocchio's ``computeJointTorqueRegressor`` (10 per body, in the order
of :data:`~nnsmc_pin.identification.parameters.BODY_PARAMETER_NAMES`); the friction columns are,
per joint ``j``, ``[v_j, tanh(v_j / v_s)]`` for its viscous and Coulomb coefficients. The Coulomb
term's sign is smoothed over ``v_s`` (:data:`COULOMB_SMOOTHING`, 0.01 rad/s by default): a filtered
velocity crosses zero with noise of a few mrad/s, where an exact sign would flip at random; the
plant's own friction uses the exact sign, so the fit's model differs from it only within a few
``v_s`` of rest.

Samples are stacked joint by joint: row ``k nv + j`` is joint ``j`` at sample ``k``, so a torque
history of shape (N, nv) is ``tau.reshape(-1)``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import StateError
from nnsmc_pin.model.inertial_parameters import PARAMETERS_PER_BODY
from nnsmc_pin.model.robot import RobotModel

Matrix = NDArray[np.float64]

COULOMB_SMOOTHING = 0.01
"""Default ``v_s`` [rad/s] of the Coulomb columns ``tanh(v / v_s)``."""


def _samples(robot: RobotModel, name: str, values: ArrayLike) -> Matrix:
    array = np.atleast_2d(np.asarray(values, dtype=float))
    if array.ndim != 2 or array.shape[1] != robot.nv:
        raise StateError(
            f"{name} needs one row of {robot.nv} joint values per sample, got shape {np.shape(values)}."
        )
    if not np.all(np.isfinite(array)):
        row = int(np.flatnonzero(~np.all(np.isfinite(array), axis=1))[0])
        raise StateError(f"{name} has a non-finite value at sample {row}: {array[row].tolist()}.")
    return array


def friction_columns(v: ArrayLike, coulomb_smoothing: float = COULOMB_SMOOTHING) -> Matrix:
    """The friction columns ``[v_j, tanh(v_j / v_s)]`` per joint. Shape (N nv, 2 nv)."""
    velocity = np.atleast_2d(np.asarray(v, dtype=float))
    count, nv = velocity.shape
    columns = np.zeros((count, nv, 2 * nv))
    joints = np.arange(nv)
    columns[:, joints, 2 * joints] = velocity
    columns[:, joints, 2 * joints + 1] = np.tanh(velocity / coulomb_smoothing)
    return columns.reshape(count * nv, 2 * nv)


def parameter_count(robot: RobotModel, friction: bool = True) -> int:
    """Columns of :func:`regressor` for ``robot``: 10 per body, 2 more per joint with friction."""
    return robot.nv * PARAMETERS_PER_BODY + (2 * robot.nv if friction else 0)


def regressor(
    robot: RobotModel,
    q: ArrayLike,
    v: ArrayLike,
    a: ArrayLike,
    friction: bool = True,
    coulomb_smoothing: float = COULOMB_SMOOTHING,
) -> Matrix:
    """The stacked regressor ``W`` with ``W pi = tau`` (``pi`` of :meth:`InertialParameters.vector`).

    Args:
        robot: The robot (its structure; its inertias are not used).
        q: Joint positions [rad], shape (N, nv) or (nv,).
        v: Joint velocities [rad/s], same shape.
        a: Joint accelerations [rad/s^2], same shape.
        friction: Whether to append the friction columns.
        coulomb_smoothing: ``v_s`` [rad/s] of the Coulomb columns.

    Returns:
        Shape (N nv, 10 nv) or, with friction, (N nv, 12 nv).

    Raises:
        StateError: A shape that is not (N, nv), or a non-finite sample (named by its index).
    """
    q, v, a = (_samples(robot, name, x) for name, x in (("q", q), ("v", v), ("a", a)))
    if not q.shape == v.shape == a.shape:
        raise StateError(f"q, v and a need the same shape, got {q.shape}, {v.shape}, {a.shape}.")
    model, data = robot.model, robot.data
    nv = robot.nv
    inertial = np.empty((q.shape[0], nv, nv * PARAMETERS_PER_BODY))
    for k in range(q.shape[0]):
        inertial[k] = pin.computeJointTorqueRegressor(model, data, q[k], v[k], a[k])
    stacked = inertial.reshape(q.shape[0] * nv, -1)
    if not friction:
        return stacked
    return np.hstack((stacked, friction_columns(v, coulomb_smoothing)))
