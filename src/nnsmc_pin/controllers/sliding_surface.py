"""Sliding surfaces: ``s = e' + lambda e``, eq. (8), and the NNSMC's first layer, eq. (18)-(20).

Every sliding-mode law of the package (SMC, adaptive SMC, Slotine-Li, NNSMC) computes
``s = e' + lambda e`` with :func:`slope_surface` (in the kernel: ``slope_surface`` of
``sliding_surface.hpp``); the NNSMC's network computes its first layer with :func:`sliding_surface`
and differentiates it with :func:`sliding_surface_gradient` (in the kernel: inline in
``adaptation.hpp`` and ``nnsmc.hpp``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.trajectory import ReferenceSample

Vector = NDArray[np.float64]


def slope_surface(slope: Vector, q: Vector, v: Vector, ref: ReferenceSample) -> tuple[Vector, Vector]:
    """``(s, e')`` with ``s = e' + lambda e`` [rad/s], ``e = q - q_d``, eq. (7)-(8) with n = 2.

    ``v - q_s' = s`` and ``q_s'' = q_d'' - lambda e'`` (eq. 13), so the model terms of the laws
    need exactly these two. A plain tuple, not a NamedTuple: this runs in every ``torque`` call,
    where building a NamedTuple would cost about as much as the arithmetic.

    Args:
        slope: lambda [1/s]. Shape (nv,).
        q: Joint positions [rad]. Shape as ``slope``.
        v: Joint velocities [rad/s]. Shape as ``slope``.
        ref: Reference sample; ``ref.q`` and ``ref.v`` shaped as ``q``.

    Returns:
        ``s`` [rad/s] and the error rate ``e' = q' - q_d'`` [rad/s], each shaped as ``q``.
    """
    edot = v - ref.v
    return edot + slope * (q - ref.q), edot


def sliding_surface(lambda1: Vector, lambda2: Vector, e: Vector, edot: Vector) -> Vector:
    """Per-joint surface ``s_i = lambda_i1 e_i + lambda_i2 e_i'`` [rad/s], eq. (19)-(20), (40).

    The inputs are ``x_i1 = (e_i, e_i')``, eq. (18), and the activation ``f_i1`` of eq. (20) is the
    identity. On the surface ``s_i = 0``, ``e_i' = -lambda_i-eqv e_i`` with the equivalent slope
    ``lambda_i-eqv = lambda_i1 / lambda_i2``, eq. (41)
    (:attr:`~nnsmc_pin.controllers.weights.NNSMCWeights.lambda_eqv`). The weights are passed
    in, not held: they are the NNSMC's explicit state
    (:class:`~nnsmc_pin.controllers.weights.NNSMCWeights`).

    Args:
        lambda1: Weight of the error [1/s]. Shape (nv,).
        lambda2: Weight of the error rate [-]. Shape (nv,).
        e: Tracking error ``q - q_d`` [rad], eq. (7). Shape (nv,).
        edot: Its rate [rad/s]. Shape (nv,).

    Returns:
        ``s``. Shape (nv,).
    """
    return lambda1 * e + lambda2 * edot


def sliding_surface_gradient(e: Vector, edot: Vector) -> tuple[Vector, Vector]:
    """``(ds/dlambda1, ds/dlambda2) = (e, e')``: the last factor of eq. (33)-(34).

    Args:
        e: Tracking error ``q - q_d`` [rad]. Shape (nv,).
        edot: Its rate [rad/s]. Shape (nv,).
    """
    return e, edot
