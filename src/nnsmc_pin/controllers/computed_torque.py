"""The model-based part of the sliding mode laws: ``M^(q) a + C^(q, v) w + G^(q)``, eq. (14).

Both SMC (eq. 14) and NNSMC use the computed torque of the *nominal* model evaluated at the reference
state ``(q_s', q_s'')``. It is computed with two RNEA calls instead of ``crba`` +
``computeCoriolisMatrix`` + ``computeGeneralizedGravity``:

The Christoffel-form Coriolis matrix is symmetric in its two velocity arguments,
``C(q, v) w = C(q, w) v``, so ``h(x) = C(q, x) x`` is a quadratic form and polarization gives
``C(q, v) w = (h(v + w) - h(v - w)) / 4``. Since ``rnea(q, x, a) = M a + h(x) + G``::

    M a + C(q, v) w + G = rnea(q, (v + w) / 2, a) - rnea_0(q, (v - w) / 2, 0)

where ``rnea_0`` runs on a copy of the model with zero gravity. This is exact (tested against the
explicit matrices in ``tests/test_controllers.py``) and cheaper.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ModelStructureError
from nnsmc_pin.model.robot import RobotModel

Vector = NDArray[np.float64]


class ComputedTorque:
    """``M^(q) a + C^(q, v) w + G^(q)`` [N m] of a nominal model, by two RNEA calls.

    Holds its own Pinocchio data, so evaluating it never touches ``robot.data`` (which the plant may
    share). Inputs are not re-validated here: this is the controllers' hot path, and the simulator
    checks the state once per step.

    Args:
        robot: The nominal (estimated) model, eq. (2).
    """

    def __init__(self, robot: RobotModel):
        self._model = robot.model
        self._data = robot.model.createData()
        self._model_no_gravity = robot.model.copy()
        self._model_no_gravity.gravity = pin.Motion.Zero()
        self._data_no_gravity = self._model_no_gravity.createData()
        self._zero = np.zeros(robot.nv)

    def __call__(self, q: Vector, v: Vector, w: Vector, a: Vector) -> Vector:
        """``M(q) a + C(q, v) w + G(q)`` [N m]. Each argument and the result: shape (nv,)."""
        return self.with_difference(q, v, v - w, a)

    def with_difference(self, q: Vector, v: Vector, d: Vector, a: Vector) -> Vector:
        """``M(q) a + C(q, v) (v - d) + G(q)`` [N m], given ``d = v - w``. Shape (nv,).

        The sliding laws know ``d = v - q_s'`` directly (it is ``s`` or ``s / lambda_2``), which
        saves two vector operations per call.
        """
        half = 0.5 * d
        tau = pin.rnea(self._model, self._data, q, v - half, a)
        tau -= pin.rnea(self._model_no_gravity, self._data_no_gravity, q, half, self._zero)
        return tau

    def slope_feedforward(self, q: Vector, v: Vector, e: Vector, edot: Vector) -> Vector:
        """``f_i = d tau_i/d lambda_i = -(C^_ii(q, v) e_i + M^_ii(q) e_i')`` [N m s]. Shape (nv,).

        The derivative of ``M^ (q_d'' - lambda e') + C^ (q_d' - lambda e) + G^`` along each joint's
        own slope ``lambda_i``: the feed-forward path of the NNSMC's full gradient
        (:mod:`nnsmc_pin.controllers.adaptation`). Only the diagonals are needed, so this takes
        ``crba`` and ``computeCoriolisMatrix`` (the Christoffel form the RNEA trick reproduces).
        """
        inertia = pin.crba(self._model, self._data, q).diagonal()
        coriolis = pin.computeCoriolisMatrix(self._model, self._data, q, v).diagonal()
        f = coriolis * e
        f += inertia * edot
        return -f

    def gravity(self, q: Vector) -> Vector:
        """``G^(q)`` [N m]. Shape (nv,)."""
        return pin.computeGeneralizedGravity(self._model, self._data, q)


def require_vector_space(robot: RobotModel) -> None:
    """Check that ``q`` lives in a vector space (nq == nv), so ``e = q - q_d`` is meaningful.

    Raises:
        ModelStructureError: The model has joints whose configuration is not a plain angle or
            position (e.g. continuous joints, stored as cos/sin pairs).
    """
    if robot.nq != robot.nv:
        raise ModelStructureError(
            f"Model {robot.name!r} has nq = {robot.nq} != nv = {robot.nv}; the joint-space "
            "controllers need e = q - q_d, i.e. revolute or prismatic joints with limits. Replace "
            "continuous joints by revolute ones in the URDF."
        )
