"""Estimators of the parameters from ``tau = W pi``: least squares, and two physically consistent fits.

- :func:`least_squares` and :func:`weighted_least_squares` estimate the base parameters
  ``beta = K pi`` (:mod:`.base_parameters`); nothing keeps them physical.
- :func:`log_cholesky` fits the full parameters through each body's log-Cholesky parameters
  (Rucker and Wensing 2022; ``pin.LogCholeskyParameters``), ``J = U U^T`` with ``U`` upper
  triangular of positive diagonal, so every estimate is consistent by construction. No solver:
  ``scipy.optimize.least_squares`` with the analytic Jacobian of ``calculateJacobian``.
- :func:`pseudo_inertia_lmi` solves the same weighted fit as a convex problem, each body's
  pseudo-inertia ``J(pi) >= epsilon I`` (Wensing, Kim and Slotine 2017), with ``clarabel`` (the
  optional extra ``identification``).

The torques determine only ``K pi``; the rest of ``pi`` (its part in the null space of ``K``) is
held near the prior by a small penalty ``lambda |N (pi - prior)|^2``, ``N = I - K^+ K``, which the
torques do not see: the base parameters are the data's, the unobservable rest is the prior's.
The LMI keeps friction coefficients >= 0; the log-Cholesky fit leaves them free.

Every fit weighs joint ``j``'s rows by ``1 / sigma_j``, the standard deviation of that joint's
residual in a first ordinary fit (unless weights are given). The standard errors of the base
parameters are the weighted least squares' ``sqrt(diag(sigma^2 (W1^T S^-1 W1)^-1))`` for every
method: the consistent fits' constraints, when inactive, do not change them to first order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError, IdentificationError
from nnsmc_pin.identification.base_parameters import BaseParameters
from nnsmc_pin.model.inertial_parameters import (
    PARAMETERS_PER_BODY,
    ConsistencyReport,
    InertialParameters,
    consistency,
    pseudo_inertia,
)

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

METHODS = ("ols", "wls", "log_cholesky", "lmi")
"""The estimators' names, as :attr:`Estimate.method` records them."""

NULL_SPACE_WEIGHT = 1e-6
"""``lambda`` of the null-space penalty, relative to the mean squared column norm of the weighted W."""

LMI_EPSILON = 1e-8
"""The LMI fit's ``J >= epsilon I`` [kg m^2 and kg], strictly inside the consistent set."""


@dataclass(frozen=True)
class Estimate:
    """An identified parameter set.

    Attributes:
        method: One of :data:`METHODS`.
        beta: The base parameters ``K pi`` (or the given columns' parameters when no base was
            given). Shape (r,).
        covariance: Their covariance. Shape (r, r).
        residual_rms: RMS of ``W pi - tau`` per joint [N m]. Shape (nv,).
        noise_std: The per-joint standard deviations the rows were weighted by [N m], or None
            (ordinary least squares). Shape (nv,).
        samples: Number of samples fitted.
        base: The base parameters, or None.
        full: Full parameters: the fit's (log-Cholesky, LMI), or for least squares the least
            change of the prior that gives ``beta`` (None without a prior).
        consistency: The full parameters' physical consistency, or None.
        coulomb_smoothing: The Coulomb columns' ``v_s`` [rad/s] of the fit, or None.
    """

    method: str
    beta: Vector
    covariance: Matrix
    residual_rms: Vector
    noise_std: Vector | None
    samples: int
    base: BaseParameters | None = None
    full: InertialParameters | None = None
    consistency: ConsistencyReport | None = None
    coulomb_smoothing: float | None = None

    @property
    def standard_errors(self) -> Vector:
        """``sqrt(diag(covariance))``. Shape (r,)."""
        return np.sqrt(np.maximum(np.diag(self.covariance), 0.0))

    @property
    def consistent(self) -> bool:
        """Whether :attr:`full` exists and is physically consistent."""
        return self.consistency is not None and self.consistency.consistent


def _torques(tau: ArrayLike, rows: int) -> Matrix:
    torques = np.asarray(tau, dtype=float)
    if torques.ndim != 2 or torques.size != rows:
        raise IdentificationError(
            f"The torques need shape (N, nv) with N nv = {rows} (the regressor's rows), got "
            f"{torques.shape}."
        )
    if not np.all(np.isfinite(torques)):
        row = int(np.flatnonzero(~np.all(np.isfinite(torques), axis=1))[0])
        raise IdentificationError(f"The torques have a non-finite value at sample {row}.")
    return torques


def _row_weights(weights: ArrayLike | None, samples: int, nv: int) -> Vector:
    if weights is None:
        return np.ones(samples * nv)
    values = np.asarray(weights, dtype=float).reshape(-1)
    if values.shape == (nv,):
        values = np.tile(values, samples)
    if values.shape != (samples * nv,) or np.any(~np.isfinite(values)) or np.any(values <= 0.0):
        raise ConfigurationError(
            f"weights must be > 0, one per joint ({nv}) or per row ({samples * nv}); got shape "
            f"{np.shape(weights)}."
        )
    return values


def _columns(w: ArrayLike, base: BaseParameters | None) -> Matrix:
    matrix = np.asarray(w, dtype=float)
    if matrix.ndim != 2:
        raise IdentificationError(f"The regressor needs 2 dimensions, got shape {matrix.shape}.")
    return matrix if base is None else base.reduce(matrix)


def _solve(columns: Matrix, torques: Matrix, row_weights: Vector) -> tuple[Vector, Matrix]:
    """Weighted least squares on ``columns``: the estimate and its covariance."""
    rows, count = columns.shape
    if rows <= count:
        raise IdentificationError(
            f"{rows // torques.shape[1]} samples of {torques.shape[1]} joints give {rows} equations "
            f"for {count} parameters; log at least {count // torques.shape[1] + 1} samples."
        )
    root = np.sqrt(row_weights)
    weighted = columns * root[:, None]
    target = torques.reshape(-1) * root
    solution, _, rank, singular = np.linalg.lstsq(weighted, target, rcond=None)
    condition = singular[0] / singular[-1] if singular[-1] > 0 else np.inf
    if rank < count or condition > 1e12:
        raise IdentificationError(
            f"The regressor has rank {rank} of {count} columns (condition number {condition:.3g}): "
            "the data do not excite every base parameter. Use a richer excitation (`nnsmc-pin "
            "excite`), more samples, or the base parameters of the robot."
        )
    residual = target - weighted @ solution
    variance = float(residual @ residual) / (rows - count)
    covariance = variance * np.linalg.inv(weighted.T @ weighted)
    return np.asarray(solution, dtype=float), covariance


def _residual_rms(prediction: Vector, torques: Matrix) -> Vector:
    residual = prediction.reshape(torques.shape) - torques
    return np.sqrt(np.mean(residual**2, axis=0))


def _joint_noise(columns: Matrix, torques: Matrix) -> Vector:
    """Per-joint residual standard deviation of an ordinary fit, corrected for the fitted columns."""
    solution, _ = _solve(columns, torques, np.ones(columns.shape[0]))
    residual = (columns @ solution).reshape(torques.shape) - torques
    samples, _ = torques.shape
    dof = max(samples - columns.shape[1] / torques.shape[1], 1.0)
    std = np.sqrt(np.sum(residual**2, axis=0) / dof)
    floor = 1e-12 * max(float(np.abs(torques).max()), 1e-300)
    return np.maximum(std, floor)


def _full_of(
    beta: Vector, base: BaseParameters | None, prior: InertialParameters | None
) -> tuple[InertialParameters | None, ConsistencyReport | None]:
    if base is None or prior is None:
        return None, None
    vector = base.full(beta, _prior_vector(base, prior))
    full = InertialParameters.from_vector(vector, base.joint_names, base.friction)
    return full, consistency(full)


def _prior_vector(base: BaseParameters, prior: InertialParameters) -> Vector:
    vector = prior.vector()
    if base.friction and prior.friction is None:
        vector = np.concatenate((vector, np.zeros(2 * len(base.joint_names))))
    if vector.shape != (base.size,):
        raise ConfigurationError(
            f"The prior has {vector.size} parameters; the base parameters are of {base.size} "
            f"({list(base.joint_names)}{', with friction' if base.friction else ''})."
        )
    return vector


def least_squares(
    w: ArrayLike,
    tau: ArrayLike,
    weights: ArrayLike | None = None,
    base: BaseParameters | None = None,
    prior: InertialParameters | None = None,
) -> Estimate:
    """Ordinary (or, with ``weights``, weighted) least squares of ``tau = W pi``.

    Args:
        w: The stacked regressor (:func:`~.regressor.regressor`), shape (N nv, p); with ``base``,
            the full one, reduced to its independent columns.
        tau: Measured torques [N m], shape (N, nv).
        weights: Per-joint (nv,) or per-row (N nv,) weights, the inverse noise variances.
        base: The base parameters; None: ``w``'s columns must be independent.
        prior: Full parameters to realize ``beta`` from (:meth:`BaseParameters.full`), for
            :attr:`Estimate.full` and its consistency.

    Raises:
        IdentificationError: Fewer equations than parameters, or a rank-deficient regressor.
    """
    columns = _columns(w, base)
    torques = _torques(tau, columns.shape[0])
    samples, nv = torques.shape
    row_weights = _row_weights(weights, samples, nv)
    beta, covariance = _solve(columns, torques, row_weights)
    full, report = _full_of(beta, base, prior)
    noise = None if weights is None else 1.0 / np.sqrt(row_weights[:nv])
    return Estimate(
        "ols" if weights is None else "wls",
        beta,
        covariance,
        _residual_rms(columns @ beta, torques),
        noise,
        samples,
        base,
        full,
        report,
        None if base is None or not base.friction else base.coulomb_smoothing,
    )


def weighted_least_squares(
    w: ArrayLike,
    tau: ArrayLike,
    base: BaseParameters | None = None,
    prior: InertialParameters | None = None,
) -> Estimate:
    """Least squares weighted by each joint's noise variance, from a first ordinary fit's residual."""
    columns = _columns(w, base)
    torques = _torques(tau, columns.shape[0])
    noise = _joint_noise(columns, torques)
    return least_squares(w, torques, 1.0 / noise**2, base, prior)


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


def _compressed(matrix: Matrix, torques: Matrix, row_weights: Vector) -> tuple[Matrix, Vector]:
    """``(R, Q^T t)`` of the weighted rows ``S^-1/2 W = Q R``: the same squared residual, p rows.

    ``|S^-1/2 (W pi - tau)|^2 = |R pi - Q^T S^-1/2 tau|^2 + const``, so the fits iterate on a
    (p, p) system instead of the (N nv, p) one.
    """
    root = np.sqrt(row_weights)
    q_matrix, r_matrix = np.linalg.qr(matrix * root[:, None])
    return r_matrix, q_matrix.T @ (torques.reshape(-1) * root)


def _null_space_penalty(
    base: BaseParameters, weighted: Matrix, prior: Vector
) -> tuple[Matrix, Vector, float]:
    projector = base.null_space_projector()
    weight = NULL_SPACE_WEIGHT * float(np.mean(np.sum(weighted**2, axis=0)))
    return projector, projector @ prior, weight


def _weights_for(
    columns: Matrix, torques: Matrix, weights: ArrayLike | None
) -> tuple[Vector, Vector | None]:
    samples, nv = torques.shape
    if weights is None:
        noise = _joint_noise(columns, torques)
        return _row_weights(1.0 / noise**2, samples, nv), noise
    row_weights = _row_weights(weights, samples, nv)
    return row_weights, 1.0 / np.sqrt(row_weights[:nv])


def _consistent_estimate(
    method: str,
    pi: Vector,
    w: Matrix,
    torques: Matrix,
    base: BaseParameters,
    row_weights: Vector,
    noise: Vector | None,
) -> Estimate:
    full = InertialParameters.from_vector(pi, base.joint_names, base.friction)
    _, covariance = _solve(base.reduce(w), torques, row_weights)
    return Estimate(
        method,
        base.of(pi),
        covariance,
        _residual_rms(w @ pi, torques),
        noise,
        torques.shape[0],
        base,
        full,
        consistency(full),
        base.coulomb_smoothing if base.friction else None,
    )


def log_cholesky(
    w: ArrayLike,
    tau: ArrayLike,
    base: BaseParameters,
    prior: InertialParameters,
    weights: ArrayLike | None = None,
    max_evaluations: int = 2000,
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

    Raises:
        IdentificationError: Too few samples or a rank-deficient regressor.
    """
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

    def residual(x: Vector) -> Vector:
        with np.errstate(all="ignore"):  # a trial step may overflow exp(); the solver rejects it
            pi, _ = parameters(x)
            return np.concatenate((weighted @ pi - target, scale * (projector @ pi - anchor)))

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
    constraints = np.vstack(blocks)
    beta, _ = _solve(columns, torques, row_weights)
    unconstrained = base.full(beta, prior_vector)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(
        scipy.sparse.csc_matrix(np.triu(0.5 * (hessian + hessian.T))),
        hessian @ unconstrained + linear,
        scipy.sparse.csc_matrix(constraints),
        np.concatenate(offsets) - constraints @ unconstrained,
        cones,
        settings,
    )
    solution = solver.solve()
    status = str(solution.status)
    if "Solved" not in status:
        raise IdentificationError(
            f"clarabel did not solve the pseudo-inertia LMI fit (status {status}); check the data's "
            "torques and units, or use --estimator log_cholesky."
        )
    pi = unconstrained + np.asarray(solution.x, dtype=float)
    return _consistent_estimate("lmi", pi, matrix, torques, base, row_weights, noise)
