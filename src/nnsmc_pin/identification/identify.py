"""The whole fit: logs in, an estimate, its identifiability and its held-out torque error out.

``nnsmc-pin identify`` runs :func:`identify`; so can a study. Each log is prepared
(:func:`~.filtering.prepare`), its last ``holdout`` fraction kept apart, and the rest stacked into
one regressor; the estimate's prior (what the null space of the base parameters keeps, and the
consistent fits' start) is the robot's own parameters with zero friction.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError, IdentificationError
from nnsmc_pin.identification.base_parameters import BaseParameters
from nnsmc_pin.identification.data import IdentificationData
from nnsmc_pin.identification.estimators import (
    Estimate,
    log_cholesky,
    pseudo_inertia_lmi,
    weighted_least_squares,
)
from nnsmc_pin.identification.filtering import prepare
from nnsmc_pin.identification.identifiability import IdentifiabilityReport
from nnsmc_pin.identification.regressor import COULOMB_SMOOTHING, regressor
from nnsmc_pin.model.inertial_parameters import FrictionParameters, InertialParameters
from nnsmc_pin.model.robot import RobotModel

Matrix = NDArray[np.float64]

ESTIMATORS = ("wls", "log_cholesky", "lmi")
"""The estimators :func:`identify` runs; ``log_cholesky`` (no solver, consistent) is the default."""

Progress = Callable[[str], None]
"""Called with a line saying which step of the fit starts."""


@dataclass(frozen=True)
class Identification:
    """What :func:`identify` found.

    Attributes:
        estimate: The estimate.
        report: Its identifiability.
        training: The prepared samples fitted, one per log.
        holdout: The prepared samples kept apart, one per log (empty without a holdout).
        predicted: The estimate's torques on each held-out part [N m]. Each (T, n).
        holdout_rms: RMS of predicted minus measured torque on the held-out parts, per joint
            [N m]; None without a holdout. Shape (n,).
    """

    estimate: Estimate
    report: IdentifiabilityReport
    training: tuple[IdentificationData, ...]
    holdout: tuple[IdentificationData, ...]
    predicted: tuple[Matrix, ...]
    holdout_rms: NDArray[np.float64] | None


def _stacked(
    robot: RobotModel, parts: Sequence[IdentificationData], base: BaseParameters
) -> tuple[Matrix, Matrix]:
    rows = []
    for d in parts:
        if d.v is None or d.a is None:
            raise ConfigurationError("The regressor needs prepared data (velocities, accelerations).")
        rows.append(regressor(robot, d.q, d.v, d.a, base.friction, base.coulomb_smoothing))
    return np.vstack(rows), np.vstack([d.tau for d in parts])


def predict(estimate: Estimate, robot: RobotModel, data: IdentificationData) -> Matrix:
    """The joint torques the estimate gives on prepared ``data`` [N m]. Shape (T, n)."""
    base = estimate.base
    if base is None or data.v is None or data.a is None:
        raise ConfigurationError("predict needs an estimate with base parameters and prepared data.")
    w = base.reduce(regressor(robot, data.q, data.v, data.a, base.friction, base.coulomb_smoothing))
    return (w @ estimate.beta).reshape(data.tau.shape)


def identify(
    logs: Sequence[IdentificationData],
    robot: RobotModel,
    estimator: str = "log_cholesky",
    friction: bool = True,
    cutoff_hz: float | None = 10.0,
    holdout: float = 0.2,
    stride: int = 1,
    prior: InertialParameters | None = None,
    coulomb_smoothing: float = COULOMB_SMOOTHING,
    progress: Progress | None = None,
) -> Identification:
    """Identify ``robot``'s parameters from ``logs``.

    Args:
        logs: Raw data (:func:`~.data.load_log`, :func:`~.data.from_result`), one per run.
        robot: The robot (its kinematics, and the prior's inertias).
        estimator: One of :data:`ESTIMATORS`.
        friction: Whether to identify viscous and Coulomb friction per joint.
        cutoff_hz: :func:`~.filtering.prepare`'s cut-off [Hz]; None: no filter.
        holdout: Fraction of each log, at its end, kept apart for the held-out error, in [0, 0.9].
        stride: :func:`~.filtering.prepare`'s thinning.
        prior: The prior; the robot's parameters with zero friction by default.
        coulomb_smoothing: ``v_s`` [rad/s] of the Coulomb columns.
        progress: Called with each step's name.

    Raises:
        ConfigurationError: An unknown estimator, a bad holdout, logs of another robot.
        IdentificationError: Too few samples or a rank-deficient regressor.
    """
    if estimator not in ESTIMATORS:
        raise ConfigurationError(f"estimator must be one of {list(ESTIMATORS)}, got {estimator!r}.")
    if not 0.0 <= holdout <= 0.9:
        raise ConfigurationError(f"holdout must be a fraction in [0, 0.9], got {holdout!r}.")
    if not logs:
        raise IdentificationError("No logs given: pass at least one run's log.")
    say = progress or (lambda line: None)
    training, held = [], []
    for log in logs:
        if log.nv != robot.nv:
            raise ConfigurationError(
                f"{log.source or 'A log'} has {log.nv} joints; robot {robot.name!r} has {robot.nv}."
            )
        prepared = prepare(log, cutoff_hz, stride=stride)
        split = int(round(prepared.samples * (1.0 - holdout)))
        training.append(prepared.window(0, split))
        if holdout > 0.0:
            held.append(prepared.window(split, prepared.samples))
    say(f"base parameters of {robot.name} ({'with' if friction else 'no'} friction)")
    base = BaseParameters.of_robot(robot, friction, coulomb_smoothing=coulomb_smoothing)
    say(f"regressor of {sum(d.samples for d in training)} samples x {robot.nv} joints")
    w, tau = _stacked(robot, training, base)
    start = prior or InertialParameters.from_robot(
        robot, FrictionParameters(np.zeros(robot.nv), np.zeros(robot.nv)) if friction else None
    )
    say(f"{estimator} fit of {base.rank} base parameters")
    try:
        if estimator == "log_cholesky":
            estimate = log_cholesky(w, tau, base, start, progress=progress)
        elif estimator == "lmi":
            estimate = pseudo_inertia_lmi(w, tau, base, start)
        else:
            estimate = weighted_least_squares(w, tau, base, start)
    except IdentificationError as e:  # say which logs
        sources = "; ".join(log.source or "a log" for log in logs)
        raise IdentificationError(f"{sources}: {e}") from e
    predicted = tuple(predict(estimate, robot, d) for d in held)
    holdout_rms = None
    if held:
        errors = np.vstack([p - d.tau for p, d in zip(predicted, held, strict=True)])
        holdout_rms = np.sqrt(np.mean(errors**2, axis=0))
    return Identification(
        estimate,
        IdentifiabilityReport.of(estimate),
        tuple(training),
        tuple(held),
        predicted,
        holdout_rms,
    )
