"""The pseudo-inertia LMI fit: the weighted fit subject to ``J_b(pi) >= epsilon I``, by ``clarabel``.

A convex quadratic program with one 4x4 semidefinite cone per body (Wensing, Kim and Slotine
2017), and ``f >= 0`` for friction; ``clarabel`` is the optional extra ``identification``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError, IdentificationError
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

LMI_EPSILON = 1e-8
"""The LMI fit's ``J >= epsilon I`` [kg m^2 and kg], strictly inside the consistent set."""


def _svec(matrix: Matrix) -> Vector:
    """Clarabel's PSD-triangle vector: the upper triangle by columns, off-diagonals times sqrt(2)."""
    size = matrix.shape[0]
    return np.array(
        [matrix[i, j] * (1.0 if i == j else np.sqrt(2.0)) for j in range(size) for i in range(j + 1)]
    )


def pseudo_inertia_lmi(
    w: ArrayLike,
    tau: ArrayLike,
    base: BaseParameters,
    prior: InertialParameters,
    weights: ArrayLike | None = None,
    epsilon: float = LMI_EPSILON,
) -> Estimate:
    """The weighted fit subject to ``J_b(pi) >= epsilon I`` per body, solved by ``clarabel``.

    A convex quadratic program with one 4x4 semidefinite cone per body (and ``f >= 0`` for
    friction); arguments as :func:`log_cholesky`.

    Raises:
        ConfigurationError: ``clarabel`` is not installed (with the install command).
        IdentificationError: Too few samples, a rank-deficient regressor, or no solution.
    """
    try:
        import clarabel
    except ImportError as e:
        raise ConfigurationError(
            "The pseudo-inertia LMI estimator needs clarabel: `pip install clarabel` (or "
            '`pip install "nnsmc-pin[identification]"`), or use --estimator log_cholesky, which '
            "needs no solver."
        ) from e
    import scipy.sparse

    matrix = np.asarray(w, dtype=float)
    columns = base.reduce(matrix)
    torques = _torques(tau, matrix.shape[0])
    row_weights, noise = _weights_for(columns, torques, weights)
    prior_vector = _prior_vector(base, prior)
    weighted, target = _compressed(matrix, torques, row_weights)
    projector, anchor, penalty = _null_space_penalty(base, weighted, prior_vector)
    size = base.size
    normalization = 1.0 / torques.size
    hessian = normalization * (weighted.T @ weighted + penalty * projector)
    linear = -normalization * (weighted.T @ target + penalty * anchor)
    nb = len(base.joint_names)
    blocks, offsets, cones = [], [], []
    for body in range(nb):
        block = np.zeros((10, size))
        for k in range(PARAMETERS_PER_BODY):
            unit = np.zeros(PARAMETERS_PER_BODY)
            unit[k] = 1.0
            block[:, body * PARAMETERS_PER_BODY + k] = _svec(pseudo_inertia(unit))
        blocks.append(-block)
        offsets.append(-_svec(epsilon * np.eye(4)))
        cones.append(clarabel.PSDTriangleConeT(4))
    if base.friction:
        friction = np.zeros((2 * nb, size))
        friction[:, nb * PARAMETERS_PER_BODY :] = -np.eye(2 * nb)
        blocks.append(friction)
        offsets.append(np.zeros(2 * nb))
        cones.append(clarabel.NonnegativeConeT(2 * nb))
    # Solve for the step d from the unconstrained optimum pi_0 (the weighted least squares' least
    # change of the prior): the objective is then small at the solution, so the solver's relative
    # gap tolerance bounds the fit's own error, not that of the torques' squared norm.
    # The step is scaled, d = D y with D = diag(H)^-1/2, so that the Hessian has a unit diagonal:
    # masses [kg], first moments [kg m], inertias [kg m^2] and friction differ by decades.
    constraints = np.vstack(blocks)
    beta, _ = _solve(columns, torques, row_weights)
    unconstrained = base.full(beta, prior_vector)
    scale = 1.0 / np.sqrt(np.maximum(np.diag(hessian), 1e-300))
    scaled = hessian * np.outer(scale, scale)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(
        scipy.sparse.csc_matrix(np.triu(0.5 * (scaled + scaled.T))),
        scale * (hessian @ unconstrained + linear),
        scipy.sparse.csc_matrix(constraints * scale),
        np.concatenate(offsets) - constraints @ unconstrained,
        cones,
        settings,
    )
    solution = solver.solve()
    status = str(solution.status)
    if status not in ("Solved", "AlmostSolved"):
        raise IdentificationError(
            f"clarabel did not solve the pseudo-inertia LMI fit (status {status}); check the data's "
            "torques and units, or use --estimator log_cholesky."
        )
    pi = unconstrained + scale * np.asarray(solution.x, dtype=float)
    return _consistent_estimate("lmi", pi, matrix, torques, base, row_weights, noise)
