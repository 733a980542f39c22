"""The NNSMC's first layer: a sliding surface with two adapted weights, eq. (18)-(20), (40)-(41)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


class SlidingSurface:
    """Per-joint surface ``s_i = lambda_i1 e_i + lambda_i2 e_i'``, eq. (19)-(20), (40).

    The inputs are ``x_i1 = (e_i, e_i')``, eq. (18), and the activation ``f_i1`` of eq. (20) is the
    identity. On the surface ``s_i = 0``, ``e_i' = -lambda_i-eqv e_i`` with the equivalent slope
    ``lambda_i-eqv = lambda_i1 / lambda_i2``, eq. (41). The weights are passed in, not held: they
    are the NNSMC's explicit state (:class:`~nnsmc_pin.controllers.adaptation.NNSMCWeights`).
    """

    def __repr__(self) -> str:
        return "SlidingSurface()"

    @staticmethod
    def value(lambda1: Vector, lambda2: Vector, e: Vector, edot: Vector) -> Vector:
        """``s = lambda1 e + lambda2 e'``, eq. (19)-(20). Shape (nv,).

        Args:
            lambda1: Weight of the error [1/s]. Shape (nv,).
            lambda2: Weight of the error rate [-]. Shape (nv,).
            e: Tracking error ``q - q_d`` [rad], eq. (7). Shape (nv,).
            edot: Its rate [rad/s]. Shape (nv,).
        """
        return lambda1 * e + lambda2 * edot

    @staticmethod
    def equivalent_slope(lambda1: Vector, lambda2: Vector) -> Vector:
        """``lambda_eqv = lambda1 / lambda2`` [1/s], eq. (41). Shape (nv,)."""
        return lambda1 / lambda2

    @staticmethod
    def gradient(e: Vector, edot: Vector) -> tuple[Vector, Vector]:
        """``(ds/dlambda1, ds/dlambda2) = (e, e')``: the last factor of eq. (33)-(34)."""
        return e, edot
