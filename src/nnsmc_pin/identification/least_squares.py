"""A fit's estimate, and (weighted) least squares of ``tau = W pi``: base parameters, not kept physical.

Every fit weighs joint ``j``'s rows by ``1 / sigma_j``, the standard deviation of that joint's
residual in a first ordinary fit (unless weights are given). The standard errors of the base
parameters are the weighted least squares' ``sqrt(diag(sigma^2 (W1^T S^-1 W1)^-1))`` for every
method: the consistent fits' constraints, when inactive, do not change them to first order. The
helpers at the end are the consistent fits' (:mod:`.log_cholesky`, :mod:`.lmi`): the weights, the
rows compressed by QR, and the null-space penalty that holds what the torques do not see near the
prior.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError, IdentificationError
from nnsmc_pin.identification.base_parameters import BaseParameters
from nnsmc_pin.model.inertial_parameters import ConsistencyReport, InertialParameters, consistency

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

NULL_SPACE_WEIGHT = 1e-6
"""``lambda`` of the null-space penalty, relative to the mean squared column norm of the weighted W."""


@dataclass(frozen=True)
class Estimate:
    """An identified parameter set.

    Attributes:
        method: ``"ols"``, ``"wls"``, ``"log_cholesky"`` or ``"lmi"``.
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
