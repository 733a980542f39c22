"""Excitation design: a Fourier series optimized for the base regressor, with a margin for its loop.

The limits are linear constraints on a time grid (:class:`.excitation.ExcitationLimits`), and
:func:`design_excitation` minimizes the base regressor's condition number (or maximizes
``log det(W^T W)``, D-optimality) under them with SLSQP.

The loop that runs the excitation must stay stable: one random excitation in three made the
1 kHz sampled SMC of the paper's arm diverge (issue 27). :func:`design_excitation` takes a
``check``, and ``nnsmc-pin excite`` passes :func:`closed_loop_check`, a short simulated run of the
scenario's SMC on the candidate that must stay bounded (no divergence, no torque saturation,
tracking error below a bound): it tests the loop as it will run, encoders, sampling and torque
limits included. A candidate that fails is scaled down toward its offsets (by ``shrink``) and
checked again. The design itself also keeps a margin for a sampled loop (``sampled_gain``): the
velocity gain times the period over the joint's inertia, ``K_j dt (M^-1(q))_jj``, stays below
:data:`SAMPLED_MARGIN` all along the trajectory. That is what failed on the paper's arm: near
the pose where both links are vertical ``M_11`` falls toward zero, the 1 kHz SMC's joint 1 chatters
between its 500 N m limits, and its log no longer holds the torque of the motion (a first
design without the margin went there).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError, IdentificationError
from nnsmc_pin.identification.base_parameters import BaseParameters
from nnsmc_pin.identification.excitation import ExcitationLimits, FourierExcitation
from nnsmc_pin.identification.regressor import regressor
from nnsmc_pin.model.robot import RobotModel

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

SAMPLED_MARGIN = 0.3
"""Default bound on ``K_j dt (M^-1)_jj`` (paper-exp keeps ``K dt / M_11`` below 0.3)."""

CRITERIA = ("condition", "d_optimal")
"""The design criteria: the base regressor's condition number, or ``-log det(W^T W)``."""


@dataclass(frozen=True)
class ExcitationDesign:
    """A designed excitation and what it achieved.

    Attributes:
        excitation: The trajectory.
        limits: The limits it keeps.
        criterion: ``"condition"`` or ``"d_optimal"``.
        condition_number: The base regressor's condition number over one period's design grid.
        log_determinant: ``log det(W^T W) / r`` over that grid.
        seed: The random start's seed.
        iterations: The optimizer's iterations.
        shrinks: How many times the closed-loop check made it scale the candidate down.
        check_notes: What the check said of the final candidate, if it ran.
    """

    excitation: FourierExcitation
    limits: ExcitationLimits
    criterion: str
    condition_number: float
    log_determinant: float
    seed: int
    iterations: int
    shrinks: int = 0
    check_notes: tuple[str, ...] = field(default_factory=tuple)


def _design_matrices(
    n: int, harmonics: int, period: float, times: Vector
) -> tuple[Matrix, Matrix, Matrix]:
    """Linear maps from the free coefficients ``[sine, cosine]`` to ``q - q0``, ``v``, ``a``."""
    size = 2 * n * (harmonics - 1)
    columns = []
    for k in range(size):
        x = np.zeros(size)
        x[k] = 1.0
        sine, cosine = x[: size // 2].reshape(n, -1), x[size // 2 :].reshape(n, -1)
        columns.append(FourierExcitation(period, sine, cosine, np.zeros(n)).table(times))
    return tuple(np.stack([c[i].reshape(-1) for c in columns], axis=1) for i in range(3))  # type: ignore[return-value]


def _from_vector(x: Vector, n: int, harmonics: int, period: float) -> FourierExcitation:
    size = n * (harmonics - 1)
    return FourierExcitation(
        period, x[:size].reshape(n, -1), x[size : 2 * size].reshape(n, -1), x[2 * size :]
    )


def _scores(
    robot: RobotModel, base: BaseParameters, excitation: FourierExcitation, times: Vector
) -> tuple[float, float]:
    q, v, a = excitation.table(times)
    columns = base.reduce(regressor(robot, q, v, a, base.friction, base.coulomb_smoothing))
    singular = np.linalg.svd(columns, compute_uv=False)
    condition = float(singular[0] / singular[-1]) if singular[-1] > 0 else float("inf")
    log_det = float(2.0 * np.sum(np.log(np.maximum(singular, 1e-300))) / singular.size)
    return condition, log_det


def design_excitation(
    robot: RobotModel,
    limits: ExcitationLimits | None = None,
    harmonics: int = 5,
    period: float = 10.0,
    criterion: str = "condition",
    seed: int = 0,
    friction: bool = True,
    design_samples: int = 60,
    limit_samples: int = 400,
    max_iterations: int = 100,
    check: Callable[[FourierExcitation], tuple[bool, str]] | None = None,
    shrink: float = 0.7,
    attempts: int = 4,
    sampled_gain: ArrayLike | None = None,
    sampled_margin: float = SAMPLED_MARGIN,
) -> ExcitationDesign:
    """An excitation within ``limits`` that minimizes the criterion.

    Args:
        robot: The robot (its kinematics; the regressor does not depend on its inertias).
        limits: The limits; :meth:`ExcitationLimits.of_robot` by default.
        harmonics: ``H`` >= 2.
        period: The base period [s].
        criterion: One of :data:`CRITERIA`.
        seed: Seed of the random start.
        friction: Whether the friction columns are part of the regressor.
        design_samples: Times per period the criterion is evaluated at.
        limit_samples: Times per period the limits are imposed at (and checked at after).
        max_iterations: SLSQP's bound.
        check: ``check(excitation) -> (ok, note)``, e.g. :func:`closed_loop_check`; a failing
            candidate is scaled by ``shrink`` toward its offsets, up to ``attempts`` times.
        shrink: The factor of each retry, in (0, 1).
        attempts: How many candidates the check may refuse.
        sampled_gain: ``K_j dt`` per joint [kg m^2]: the sampled loop's velocity gain times its
            period (the SMC's robust gain, :func:`~.excitation_scenario.sampled_gain`); the design
            keeps ``K_j dt (M^-1(q))_jj <= sampled_margin`` on its grid. None: no such constraint.
        sampled_margin: That bound, in (0, 2): the discrete loop ``e'_(k+1) = (1 - K dt / M) e'_k``
            chatters beyond 1 and diverges beyond 2.

    Raises:
        ConfigurationError: A bad criterion, harmonics, period or shrink.
        IdentificationError: The optimizer finds no excitation within the limits, or every
            candidate fails the check.
    """
    import scipy.optimize  # here, not at the top: the CLI's start imports no scipy

    if criterion not in CRITERIA:
        raise ConfigurationError(f"criterion must be one of {list(CRITERIA)}, got {criterion!r}.")
    if harmonics < 2 or not period > 0.0 or not 0.0 < shrink < 1.0:
        raise ConfigurationError(
            f"harmonics must be >= 2, period > 0 s and shrink in (0, 1); got {harmonics}, "
            f"{period!r}, {shrink!r}."
        )
    limits = limits or ExcitationLimits.of_robot(robot)
    n = robot.nv
    if limits.lower.shape != (n,):
        raise ConfigurationError(f"The limits are for {limits.lower.size} joints; the robot has {n}.")
    outside = np.flatnonzero(
        (limits.lower < robot.model.lowerPositionLimit) | (limits.upper > robot.model.upperPositionLimit)
    )
    if outside.size:
        j = int(outside[0])
        raise ConfigurationError(
            f"The excitation's position limits of {robot.joint_names[j]} [{limits.lower[j]:g}, "
            f"{limits.upper[j]:g}] rad leave the joint's [{robot.model.lowerPositionLimit[j]:g}, "
            f"{robot.model.upperPositionLimit[j]:g}] rad; keep them inside (ExcitationLimits.of_robot)."
        )
    base = BaseParameters.of_robot(robot, friction)
    design_times = np.linspace(0.0, period, design_samples, endpoint=False)
    limit_times = np.linspace(0.0, period, limit_samples, endpoint=False)
    to_q, to_v, to_a = _design_matrices(n, harmonics, period, limit_times)
    free = 2 * n * (harmonics - 1)
    rng = np.random.default_rng(seed)
    centre = 0.5 * (limits.lower + limits.upper)
    start = np.concatenate((rng.normal(size=free), centre))
    for _ in range(60):  # scale the random start into the limits
        if limits.violation(_from_vector(start, n, harmonics, period), limit_times) == 0.0:
            break
        start[:free] *= 0.5
    tile = len(limit_times)
    offsets_map = np.tile(np.eye(n), (tile, 1))

    def constraint(x: Vector) -> Vector:
        coefficients, offsets = x[:free], x[free:]
        q = to_q @ coefficients + offsets_map @ offsets
        v, a = to_v @ coefficients, to_a @ coefficients
        return np.concatenate(
            (
                q - np.tile(limits.lower, tile),
                np.tile(limits.upper, tile) - q,
                np.tile(limits.velocity, tile) - v,
                np.tile(limits.velocity, tile) + v,
                np.tile(limits.acceleration, tile) - a,
                np.tile(limits.acceleration, tile) + a,
            )
        )

    jacobian = np.vstack(
        (
            np.hstack((to_q, offsets_map)),
            -np.hstack((to_q, offsets_map)),
            -np.hstack((to_v, np.zeros((to_v.shape[0], n)))),
            np.hstack((to_v, np.zeros((to_v.shape[0], n)))),
            -np.hstack((to_a, np.zeros((to_a.shape[0], n)))),
            np.hstack((to_a, np.zeros((to_a.shape[0], n)))),
        )
    )

    def objective(x: Vector) -> float:
        condition, log_det = _scores(robot, base, _from_vector(x, n, harmonics, period), design_times)
        return float(np.log(condition)) if criterion == "condition" else -log_det

    constraints: list[dict[str, Any]] = [{"type": "ineq", "fun": constraint, "jac": lambda x: jacobian}]
    if sampled_gain is not None:
        if not 0.0 < sampled_margin < 2.0:
            raise ConfigurationError(f"sampled_margin must be in (0, 2), got {sampled_margin!r}.")
        gain = np.broadcast_to(np.asarray(sampled_gain, dtype=float), (n,))
        margin_times = limit_times[:: max(1, limit_samples // 100)]

        def sampled_loop(x: Vector) -> Vector:
            q, _, _ = _from_vector(x, n, harmonics, period).table(margin_times)
            inverse = np.array([np.diag(pin.computeMinverse(robot.model, robot.data, qk)) for qk in q])
            return (sampled_margin - gain * inverse).reshape(-1)

        constraints.append({"type": "ineq", "fun": sampled_loop})
        for _ in range(60):  # the start must keep it too: shrink toward the offsets
            if np.all(sampled_loop(start) >= 0.0):
                break
            start[:free] *= 0.7
    fit = scipy.optimize.minimize(
        objective,
        start,
        method="SLSQP",
        constraints=constraints,
        options={"maxiter": max_iterations, "ftol": 1e-6},
    )
    x = fit.x if np.all(np.isfinite(fit.x)) else start
    excitation = _pull_inside(_from_vector(x, n, harmonics, period), limits, limit_times)
    if sampled_gain is not None:
        for _ in range(200):  # SLSQP keeps it to a tolerance: make it hold on the grid
            vector = np.concatenate(
                (excitation.sine.ravel(), excitation.cosine.ravel(), excitation.offsets)
            )
            if np.all(sampled_loop(vector) >= 0.0):
                break
            excitation = _scaled(excitation, 0.99)
        else:
            raise IdentificationError(
                f"No excitation about the offsets {excitation.offsets.tolist()} keeps K dt M^-1 "
                f"below {sampled_margin:g}: the pose itself is too light for the sampled loop's gain."
            )
    notes: list[str] = []
    shrinks = 0
    if check is not None:
        for shrinks in range(attempts + 1):
            ok, note = check(excitation)
            notes.append(note)
            if ok:
                break
            if shrinks == attempts:
                raise IdentificationError(
                    f"Every excitation candidate failed the closed-loop check ({attempts + 1} tried, "
                    f"the last scaled by {shrink**attempts:.3g}): {note}. Lower the limits "
                    "(velocity, acceleration) or the gains."
                )
            excitation = _scaled(excitation, shrink)
    condition, log_det = _scores(robot, base, excitation, design_times)
    return ExcitationDesign(
        excitation, limits, criterion, condition, log_det, seed, int(fit.nit), shrinks, tuple(notes)
    )


def _scaled(excitation: FourierExcitation, factor: float) -> FourierExcitation:
    """The excitation with its motion about the offsets (and so v and a) scaled by ``factor``."""
    return FourierExcitation(
        excitation.period, excitation.sine * factor, excitation.cosine * factor, excitation.offsets
    )


def _pull_inside(
    excitation: FourierExcitation, limits: ExcitationLimits, times: Vector
) -> FourierExcitation:
    """SLSQP keeps its constraints to a tolerance: scale the motion until it is inside exactly.

    Raises:
        IdentificationError: The offsets themselves are outside the position limits.
    """
    for _ in range(200):
        if limits.violation(excitation, times) == 0.0:
            return excitation
        excitation = _scaled(excitation, 0.999)
    raise IdentificationError(
        f"The excitation's offsets {excitation.offsets.tolist()} lie outside the position limits "
        f"[{limits.lower.tolist()}, {limits.upper.tolist()}]; widen them or check the robot."
    )
