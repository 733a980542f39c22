"""Physically consistent inertial parameters: the pseudo-inertia matrix and the projection onto it.

``theta`` stacks, body by body, Pinocchio's ``Inertia.toDynamicParameters()``:
``(m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz)`` with the rotational inertia about
the joint frame's origin. The physically consistent set is that of Wensing, Kim and Slotine (2017),
"Linear matrix inequalities for physically consistent inertial parameter identification: a
statistical perspective on the mass distribution", IEEE Robotics and Automation Letters 3(1),
60-67: the pseudo-inertia matrix (``pin.PseudoInertia``)

    J = [[Sigma, h], [h^T, m]],   Sigma = 1/2 tr(I) 1 - I,   h = m c,

must be positive semi-definite. ``J >= 0`` is equivalent to a non-negative mass density: mass
``m >= 0``, the inertia about the COM positive semi-definite *and* the triangle inequalities on its
principal moments. The projection (:func:`project_consistent`) clips the eigenvalues of ``J`` at
``min_eigenvalue`` (the Frobenius-nearest such matrix) and then raises ``m`` to ``min_mass`` by
adding to ``J_44``, which keeps ``J`` positive semi-definite. It is applied only when a body
violates the constraints, so a consistent estimate is never altered. The Slotine-Li controller
(:mod:`.slotine_li`) projects its estimate after every step; the kernel's twin is
``project_consistent`` in ``slotine_li.hpp``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

PARAMETERS_PER_BODY = 10
"""Dynamic parameters of one rigid body: mass, first moment (3), rotational inertia (6)."""

DEFAULT_MIN_MASS = 1e-3
"""Default lower bound of every body's estimated mass [kg]."""


def pseudo_inertia(parameters: ArrayLike) -> Matrix:
    """Pseudo-inertia matrices ``J`` of bodies from their dynamic parameters (``pin.PseudoInertia``).

    Args:
        parameters: Pinocchio's dynamic parameters, body by body. Shape (10 nb,) or (nb, 10).

    Returns:
        ``[[1/2 tr(I) 1 - I, h], [h^T, m]]`` per body [kg m^2, kg m, kg]. Shape (nb, 4, 4).
    """
    p = np.asarray(parameters, dtype=float).reshape(-1, PARAMETERS_PER_BODY)
    return np.stack([pin.PseudoInertia.FromDynamicParameters(body).toMatrix() for body in p])


def parameters_from_pseudo_inertia(J: ArrayLike) -> Vector:
    """Inverse of :func:`pseudo_inertia`: ``I = tr(Sigma) 1 - Sigma``. Shape (10 nb,).

    ``pin.PseudoInertia.FromMatrix`` reads the upper-right ``h`` and the upper-left block as it is,
    so ``J`` is symmetrized first: an eigen-reconstruction ``V diag(l) V^T`` is symmetric only up
    to rounding, and the kernel's twin (``slotine_li.hpp``) averages the two halves in the same way.

    Args:
        J: Pseudo-inertia matrices, body by body. Shape (nb, 4, 4).
    """
    J = np.asarray(J, dtype=float)
    symmetric = 0.5 * (J + np.swapaxes(J, 1, 2))
    return np.concatenate(
        [pin.PseudoInertia.FromMatrix(body).toDynamicParameters() for body in symmetric]
    )


def project_consistent(
    parameters: Vector, min_mass: float = DEFAULT_MIN_MASS, min_eigenvalue: float = 0.0
) -> Vector:
    """Project dynamic parameters onto ``J >= min_eigenvalue`` and ``m >= min_mass``, in place.

    Bodies that already satisfy both are left bit-for-bit unchanged.

    Args:
        parameters: Dynamic parameters, body by body; modified in place. Shape (10 nb,).
        min_mass: Smallest admissible mass [kg], >= 0.
        min_eigenvalue: Smallest admissible eigenvalue of each pseudo-inertia matrix, >= 0.

    Returns:
        ``parameters``.
    """
    p = parameters.reshape(-1, PARAMETERS_PER_BODY)
    J = pseudo_inertia(p)
    eigenvalues, eigenvectors = np.linalg.eigh(J)
    bad = (eigenvalues[:, 0] < min_eigenvalue) | (p[:, 0] < min_mass)
    if not bad.any():
        return parameters
    clipped = np.maximum(eigenvalues[bad], min_eigenvalue)
    vectors = eigenvectors[bad]
    J_bad = np.einsum("bij,bj,bkj->bik", vectors, clipped, vectors)
    # Adding (min_mass - m) e4 e4^T >= 0 keeps J positive semi-definite.
    J_bad[:, 3, 3] = np.maximum(J_bad[:, 3, 3], min_mass)
    p[bad] = parameters_from_pseudo_inertia(J_bad).reshape(-1, PARAMETERS_PER_BODY)
    return parameters


def is_consistent(parameters: ArrayLike, tolerance: float = 1e-9) -> bool:
    """Whether every body's pseudo-inertia matrix is positive semi-definite, up to ``tolerance``."""
    return bool(np.all(np.linalg.eigvalsh(pseudo_inertia(parameters))[:, 0] >= -tolerance))
