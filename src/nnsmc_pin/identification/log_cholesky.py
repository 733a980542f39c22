"""The log-Cholesky fit: consistent by construction, no solver beyond scipy.

Each body's pseudo-inertia is ``J = U U^T`` with ``U`` upper triangular of positive diagonal, in
its log-Cholesky parameters (Rucker and Wensing 2022; ``pin.LogCholeskyParameters``), so every
estimate is physically consistent. ``scipy.optimize.least_squares`` fits them with the analytic
Jacobian of ``calculateJacobian``. The torques determine only ``K pi``; the rest of ``pi`` (its
part in the null space of ``K``) is held near the prior by a small penalty
``lambda |N (pi - prior)|^2``, ``N = I - K^+ K``, which the torques do not see. Friction is left
free.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import IdentificationError
from nnsmc_pin.identification.base_parameters import BaseParameters
from nnsmc_pin.identification.least_squares import (
    Estimate,
    _compressed,
    _consistent_estimate,
    _null_space_penalty,
    _prior_vector,
    _solve,
    _torques,
    _weights_for,
)
from nnsmc_pin.model.inertial_parameters import PARAMETERS_PER_BODY, InertialParameters, pseudo_inertia

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


def _consistent_start(vector: Vector, nb: int) -> Vector:
    """The bodies of ``vector`` pushed into the consistent set (eigenvalues clipped), for a start."""
    start = vector.copy()
    for body in range(nb):
        rows = slice(body * PARAMETERS_PER_BODY, (body + 1) * PARAMETERS_PER_BODY)
        eigenvalues, vectors = np.linalg.eigh(pseudo_inertia(start[rows]))
        floor = 1e-9 * max(float(eigenvalues[-1]), 1e-6)
        start[rows] = _from_pseudo_inertia((vectors * np.maximum(eigenvalues, floor)) @ vectors.T)
    return start


def _from_pseudo_inertia(matrix: Matrix) -> Vector:
    """The ten parameters of a pseudo-inertia: ``m = J33``, ``h = J[:3, 3]``, ``I = tr(S) 1 - S``."""
    sigma = matrix[:3, :3]
    inertia = np.trace(sigma) * np.eye(3) - sigma
    return np.array(
        [
            matrix[3, 3],
            *matrix[:3, 3],
            inertia[0, 0],
            inertia[0, 1],
            inertia[1, 1],
            inertia[0, 2],
            inertia[1, 2],
            inertia[2, 2],
        ]
    )


def log_cholesky_of(body: ArrayLike) -> Vector:
    """The log-Cholesky parameters ``theta`` of a body with a positive definite pseudo-inertia.

    The inverse of ``pin.LogCholeskyParameters(theta).toDynamicParameters()``, which Pinocchio
    does not bind: ``J = U U^T``, ``U = e^alpha [[e^d1, s12, s13, t1], [0, e^d2, s23, t2],
    [0, 0, e^d3, t3], [0, 0, 0, 1]]``, ``theta = (alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3)``.

    Raises:
        IdentificationError: The pseudo-inertia is not positive definite.
    """
    matrix = pseudo_inertia(body)
    flip = np.eye(4)[::-1]
    try:
        lower = np.linalg.cholesky(flip @ matrix @ flip)
    except np.linalg.LinAlgError as e:
        raise IdentificationError(
            f"A body's pseudo-inertia is not positive definite (eigenvalues "
            f"{np.linalg.eigvalsh(matrix).tolist()}): it has no log-Cholesky parameters."
        ) from e
    upper = flip @ lower @ flip
    scale = upper[3, 3]
    u = upper / scale
    return np.array(
        [
            np.log(scale),
            np.log(u[0, 0]),
            np.log(u[1, 1]),
            np.log(u[2, 2]),
            u[0, 1],
            u[1, 2],
            u[0, 2],
            u[0, 3],
            u[1, 3],
            u[2, 3],
        ]
    )


def log_cholesky(
    w: ArrayLike,
    tau: ArrayLike,
    base: BaseParameters,
    prior: InertialParameters,
    weights: ArrayLike | None = None,
    max_evaluations: int = 2000,
    progress: Callable[[str], None] | None = None,
) -> Estimate:
    """The weighted fit over consistent parameters, through each body's log-Cholesky parameters.

    Starts from the weighted least squares' full parameters (the least change of ``prior``), with
    each body's pseudo-inertia eigenvalues clipped to ``1e-9`` of its largest: a start near the
    boundary of the consistent set, where the paper's point-mass links lie (a start deeper inside
    left Levenberg-Marquardt far from the optimum, whose log-Cholesky coordinates tend to minus
    infinity there). Friction is left free (Levenberg-Marquardt takes no bounds; ``f = s^2``
    converged worse): a friction coefficient below zero is reported, not hidden.

    Args:
        w: The full stacked regressor, shape (N nv, p).
        tau: Measured torques [N m], shape (N, nv).
        base: The base parameters (the fit's null-space penalty and the reported ``beta``).
        prior: The full parameters that the unobservable part stays near.
        weights: Per-joint or per-row weights; None: from a first ordinary fit's residual.
        max_evaluations: Bound on the solver's function evaluations.
        progress: Called every 250 evaluations with a line (evaluations, weighted cost).

    Raises:
        IdentificationError: Too few samples or a rank-deficient regressor.
    """
    import scipy.optimize  # here, not at the top: the CLI's start imports no scipy

    matrix = np.asarray(w, dtype=float)
    columns = base.reduce(matrix)
    torques = _torques(tau, matrix.shape[0])
    row_weights, noise = _weights_for(columns, torques, weights)
    beta, _ = _solve(columns, torques, row_weights)
    prior_vector = _prior_vector(base, prior)
    nb = len(base.joint_names)
    start = _consistent_start(base.full(beta, prior_vector), nb)
    weighted, target = _compressed(matrix, torques, row_weights)
    projector, anchor, penalty = _null_space_penalty(base, weighted, prior_vector)
    scale = np.sqrt(penalty)

    def parameters(x: Vector) -> tuple[Vector, Matrix]:
        pi = x.copy()
        jacobian = np.eye(x.size)
        for body in range(nb):
            rows = slice(body * PARAMETERS_PER_BODY, (body + 1) * PARAMETERS_PER_BODY)
            chol = pin.LogCholeskyParameters(x[rows])
            pi[rows] = np.asarray(chol.toDynamicParameters())
            jacobian[rows, rows] = np.asarray(chol.calculateJacobian())
        return pi, jacobian

    evaluations = [0]

    def residual(x: Vector) -> Vector:
        with np.errstate(all="ignore"):  # a trial step may overflow exp(); the solver rejects it
            pi, _ = parameters(x)
            values = np.concatenate((weighted @ pi - target, scale * (projector @ pi - anchor)))
        evaluations[0] += 1
        if progress is not None and evaluations[0] % 250 == 0:
            progress(
                f"log-Cholesky fit: {evaluations[0]} of at most {max_evaluations} evaluations, "
                f"cost {0.5 * float(values @ values):.6g}"
            )
        return values

    def jacobian(x: Vector) -> Matrix:
        _, d_pi = parameters(x)
        return np.vstack((weighted @ d_pi, scale * projector @ d_pi))

    x0 = start.copy()
    for body in range(nb):
        rows = slice(body * PARAMETERS_PER_BODY, (body + 1) * PARAMETERS_PER_BODY)
        x0[rows] = log_cholesky_of(start[rows])
    fit = scipy.optimize.least_squares(
        residual,
        x0,
        jac=jacobian,
        method="lm",
        x_scale=1.0,  # "jac" scaling stalled on the point-mass links' vanishing columns
        xtol=1e-12,
        ftol=1e-12,
        max_nfev=max_evaluations,
    )
    pi, _ = parameters(fit.x)
    return _consistent_estimate("log_cholesky", pi, matrix, torques, base, row_weights, noise)
