"""The explicit one-step schemes: classical RK4 and the Dormand-Prince 5(4) pair, as pure functions.

Written once, for a first-order system ``y' = rate(t, y)``; the arm steps ``y = (q, qdot)``
through :func:`joint_rate`. The integrator objects (:mod:`.integrators`), the plants' substeps and
the hydraulic bench call them, with the step-size rule of :mod:`.step_control`; their linear
stability limits on the real axis are :data:`RK4_STABILITY_LIMIT` and :data:`DP5_STABILITY_LIMIT`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


Acceleration = Callable[..., Vector]
"""``accel(t, q, v) -> qddot``: joint acceleration [rad/s^2] at time ``t`` [s]. Shape (nv,). The
simulator's closed loop also takes ``sign``, the Coulomb friction's sign to hold (for Jacobians)."""

RK4_STABILITY_LIMIT = 2.785293563405282
"""Largest ``h |lambda|`` for which RK4 is stable on a real negative eigenvalue ``lambda``."""

DP5_STABILITY_LIMIT = 3.3066
"""Largest ``h |lambda|`` for which the fifth-order Dormand-Prince solution is stable (real axis)."""

# Dormand & Prince (1980) coefficients, as in Hairer, Norsett & Wanner, Solving ODEs I, Table 5.2.
DP45_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
DP45_A = (
    np.array([1 / 5]),
    np.array([3 / 40, 9 / 40]),
    np.array([44 / 45, -56 / 15, 32 / 9]),
    np.array([19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]),
    np.array([9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]),
    np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]),
)
DP45_B = DP45_A[5]
"""Fifth-order weights; stage 7 is evaluated at the new state (FSAL), so ``DP45_A[5]`` is ``DP45_B``."""
DP45_EXPONENT = -0.2
"""``-1 / (4 + 1)``: the step-size rule's exponent for the embedded fourth-order error estimate."""
DP45_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
"""Fifth- minus fourth-order weights over the seven stages: the local error estimate."""
DP45_D = np.array(
    [
        -12715105075 / 11282082432,
        0.0,
        87487479700 / 32700410799,
        -10690763975 / 1880347072,
        701980252875 / 199316789632,
        -1453857185 / 822651844,
        69997945 / 29380423,
    ]
)
"""Weights of the dense output's last coefficient over the seven stages (Hairer, Norsett & Wanner,
Solving ODEs I, II.6, and their code ``DOPRI5``: Dormand & Prince's continuous extension of order 4)."""


def rk4_state_step(
    rate: Callable[[float, Vector], Vector],
    t: float,
    x: Vector,
    h: float,
    k1: Vector | None = None,
) -> Vector:
    """One classical RK4 step of a first-order system ``x' = rate(t, x)``: the one RK4.

    The arm's :func:`rk4_step`, the hydraulic bench's fixed substeps
    (:mod:`~nnsmc_pin.plant.hydraulics.stepping`) and :mod:`~nnsmc_pin.plant.hydraulics.bandwidth`
    step through it; the kernel's twin is ``RK4`` in ``nnsmc/plant/integrators.hpp``.

    Args:
        rate: ``x'`` at ``(t, x)``, called at ``t`` (unless ``k1`` is given), ``t + h/2`` (twice)
            and ``t + h``.
        t: Time at the start of the step [s].
        x: State at ``t``. Not modified.
        h: Step [s].
        k1: ``rate(t, x)`` if the caller already has it.

    Returns:
        The state at ``t + h``, a new array.
    """
    half = 0.5 * h
    if k1 is None:
        k1 = rate(t, x)
    k2 = rate(t + half, x + half * k1)
    k3 = rate(t + half, x + half * k2)
    k4 = rate(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


def joint_rate(accel: Acceleration, n: int) -> Callable[[float, Vector], Vector]:
    """``y' = (qdot, accel(t, q, qdot))`` of ``y = (q, qdot)``, the first-order form of the arm."""

    def rate(t: float, y: Vector) -> Vector:
        return np.concatenate((y[n:], accel(t, y[:n], y[n:])))

    return rate


def rk4_step(
    accel: Acceleration, t: float, q: Vector, v: Vector, h: float, a1: Vector | None = None
) -> tuple[Vector, Vector]:
    """One RK4 step (:func:`rk4_state_step`) of ``qdot = v, vdot = accel(t, q, v)``.

    Args:
        accel: Joint acceleration function, called four times, at ``t``, ``t + h/2`` (twice) and
            ``t + h``.
        t: Time at the start of the step [s].
        q: Joint positions at ``t`` [rad]. Shape (nv,).
        v: Joint velocities at ``t`` [rad/s]. Shape (nv,).
        h: Step [s].
        a1: ``accel(t, q, v)`` if the caller already has it; it is then not evaluated again.

    Returns:
        New arrays ``(q, v)`` at ``t + h``. The inputs are not modified.
    """
    n = q.shape[0]
    k1 = None if a1 is None else np.concatenate((v, a1))
    y = rk4_state_step(joint_rate(accel, n), t, np.concatenate((q, v)), h, k1)
    return y[:n], y[n:]


def integrate(
    accel: Acceleration, q0: Vector, v0: Vector, h: float, steps: int, t0: float = 0.0
) -> tuple[Vector, Vector]:
    """Integrate ``steps`` RK4 steps of size ``h`` [s] from ``(q0, v0)`` at ``t0`` [s].

    Returns:
        ``(q, v)`` at ``t0 + steps h``. Each shape (nv,).
    """
    q, v = np.array(q0, dtype=float), np.array(v0, dtype=float)
    for k in range(steps):
        q, v = rk4_step(accel, t0 + k * h, q, v, h)
    return q, v


def dp45_step(
    accel: Acceleration, t: float, q: Vector, v: Vector, h: float, a1: Vector | None = None
) -> tuple[Vector, Vector, Vector, Vector]:
    """One Dormand-Prince step without step-size control.

    Args:
        accel: Joint acceleration function, called six times (seven without ``a1``).
        t: Time at the start of the step [s].
        q: Joint positions at ``t`` [rad]. Shape (nv,).
        v: Joint velocities at ``t`` [rad/s]. Shape (nv,).
        h: Step [s].
        a1: ``accel(t, q, v)`` if the caller has it (FSAL: the previous step's ``a_next``).

    Returns:
        ``(q_next, v_next, a_next, error)``: the fifth-order solution at ``t + h``, the
        acceleration there, and the embedded estimate of the local error of the fourth-order
        solution, stacked as ``(q, v)``. Shapes (nv,), (nv,), (nv,), (2 nv,).
    """
    n = q.shape[0]
    y = np.concatenate((q, v))
    stages = np.empty((7, 2 * n))
    stages[0, :n] = v
    stages[0, n:] = accel(t, q, v) if a1 is None else a1
    y_new = dp45_stages(joint_rate(accel, n), t, y, h, stages)
    return y_new[:n], y_new[n:], stages[6, n:], dp45_error(h, stages)


def dp45_stages(
    rate: Callable[[float, Vector], Vector], t: float, y: Vector, h: float, stages: Vector
) -> Vector:
    """Stages 2-7 of a Dormand-Prince step of ``y' = rate(t, y)``: the one stage loop.

    The arm's :class:`~.dormand_prince.DormandPrince45` (on ``y = (q, qdot)``, by
    :func:`joint_rate`) and the bench's error-controlled steps
    (:mod:`~nnsmc_pin.plant.hydraulics.stepping`) call it; the kernel's twin is ``DP45Stages`` in
    ``integrators.hpp``. The sums run in stage order, zero weights skipped, as the kernel's.

    Args:
        rate: ``y'`` at ``(t, y)``, called six times.
        t: Time at the start of the step [s].
        y: The state at ``t``. Shape (m,).
        h: Step [s].
        stages: Rows of ``y'`` per stage, the first one filled; rows 2-7 are written. Shape (7, m).

    Returns:
        The fifth-order solution at ``t + h``. Shape (m,).
    """
    for i, row in enumerate(DP45_A, start=1):
        y_i = y + h * weighted(row, stages)
        stages[i] = rate(t + DP45_C[i] * h, y_i)
    return y_i


def dp45_error(h: float, stages: Vector) -> Vector:
    """The embedded estimate of the local error of a step ``h`` [s] from its seven stages."""
    return h * weighted(DP45_E, stages)


def weighted(weights: Vector, stages: Vector) -> Vector:
    """``sum_j w_j k_j`` over the first ``len(weights)`` stages in stage order, zero weights skipped.

    The kernel's ``weighted`` (``integrators.hpp``) sums alike, so the two engines agree bit for bit.
    """
    total = weights[0] * stages[0]
    for j in range(1, weights.shape[0]):
        w = weights[j]
        if w != 0.0:
            total = total + w * stages[j]
    return total


def dp45_dense_output(y: Vector, y_new: Vector, stages: Vector, h: float) -> Vector:
    """The coefficients of the dense output of one accepted Dormand-Prince step.

    The continuous extension of order 4 (:data:`DP45_D`), in the form of Hairer's ``DOPRI5``, so that
    :func:`dp45_interpolate` evaluates it in a Horner scheme. The kernel's twin is in
    ``integrators.hpp``.

    Args:
        y: ``(q, v)`` at the start of the step. Shape (2 nv,).
        y_new: The fifth-order solution at the end of the step. Shape (2 nv,).
        stages: The step's seven stages, rows of ``(qdot, qddot)``; row 7 is the derivative at
            ``y_new``. Shape (7, 2 nv).
        h: The step [s].

    Returns:
        Five rows of coefficients. Shape (5, 2 nv).
    """
    change = y_new - y
    start_slope = h * stages[0] - change
    return np.stack(
        (y, change, start_slope, change - h * stages[6] - start_slope, h * (DP45_D @ stages))
    )


def dp45_interpolate(dense: Vector, theta: float) -> Vector:
    """The state at the fraction ``theta`` in [0, 1] of a step with dense output ``dense``.

    ``theta = 0`` gives the step's start and ``theta = 1`` its fifth-order end, to rounding; in
    between the error is of order 4 in the step, the order of the embedded error estimate.

    Returns:
        ``(q, v)``, a new array. Shape (2 nv,).
    """
    rest = 1.0 - theta
    return dense[0] + theta * (dense[1] + rest * (dense[2] + theta * (dense[3] + rest * dense[4])))
