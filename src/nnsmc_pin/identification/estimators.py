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

from nnsmc_pin.identification.least_squares import (
    NULL_SPACE_WEIGHT,
    Estimate,
    least_squares,
    weighted_least_squares,
)
from nnsmc_pin.identification.lmi import LMI_EPSILON, pseudo_inertia_lmi
from nnsmc_pin.identification.log_cholesky import log_cholesky, log_cholesky_of

__all__ = [
    "LMI_EPSILON",
    "METHODS",
    "NULL_SPACE_WEIGHT",
    "Estimate",
    "least_squares",
    "log_cholesky",
    "log_cholesky_of",
    "pseudo_inertia_lmi",
    "weighted_least_squares",
]

METHODS = ("ols", "wls", "log_cholesky", "lmi")
"""The estimators' names, as :attr:`Estimate.method` records them."""
