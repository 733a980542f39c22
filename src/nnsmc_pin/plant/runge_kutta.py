"""The explicit one-step schemes: classical RK4 and the Dormand-Prince 5(4) pair, as pure functions.

The integrator objects (:mod:`.integrators`) and the plants' substeps call them; their linear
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


def rk4_step(
    accel: Acceleration, t: float, q: Vector, v: Vector, h: float, a1: Vector | None = None
) -> tuple[Vector, Vector]:
    """One RK4 step of ``qdot = v, vdot = accel(t, q, v)``.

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
    half = 0.5 * h
    if a1 is None:
        a1 = accel(t, q, v)
    v2 = v + half * a1
    a2 = accel(t + half, q + half * v, v2)
    v3 = v + half * a2
    a3 = accel(t + half, q + half * v2, v3)
    v4 = v + h * a3
    a4 = accel(t + h, q + h * v3, v4)
    sixth = h / 6.0
    q_next = q + sixth * (v + 2.0 * (v2 + v3) + v4)
    v_next = v + sixth * (a1 + 2.0 * (a2 + a3) + a4)
    return q_next, v_next


def rk4_state_step(rate: Callable[[float, Vector], Vector], t: float, x: Vector, h: float) -> Vector:
    """One classical RK4 step of a first-order system ``x' = rate(t, x)``.

    The hydraulic bench's method (:class:`~nnsmc_pin.plant.hydraulics.plant.HydraulicPlant`
    and :mod:`~nnsmc_pin.plant.hydraulics.bandwidth`; the kernel's twin is in
    ``plant/hydraulics/hydraulic_plant.hpp``), whose pressures and spools are states without a
    second-order form.
    It is RK4 as :func:`rk4_step`, but not bit for bit on the joints: :func:`rk4_step` integrates
    ``(q, qdot)`` with ``q' = qdot`` from the velocity stages and sums ``2 (k2 + k3)``, this one
    sums ``2 k2 + 2 k3``.

    Args:
        rate: ``x'`` at ``(t, x)``, called at ``t``, ``t + h/2`` (twice) and ``t + h``.
        t: Time at the start of the step [s].
        x: State at ``t``. Not modified.
        h: Step [s].

    Returns:
        The state at ``t + h``, a new array.
    """
    k1 = rate(t, x)
    k2 = rate(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = rate(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = rate(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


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
    y_new = dp45_stages(accel, t, y, h, stages)
    return y_new[:n], y_new[n:], stages[6, n:], h * (DP45_E @ stages)


def dp45_stages(accel: Acceleration, t: float, y: Vector, h: float, stages: Vector) -> Vector:
    """Stages 2-7 of a Dormand-Prince step: the one stage loop of the Python engine.

    :func:`dp45_step` and :class:`DormandPrince45` call it; the kernel's twin is in
    ``integrators.hpp``.

    Args:
        accel: Joint acceleration function, called six times.
        t: Time at the start of the step [s].
        y: ``(q, v)`` at ``t``. Shape (2 nv,).
        h: Step [s].
        stages: Rows of ``(qdot, qddot)`` per stage, the first one filled; rows 2-7 are written.
            Shape (7, 2 nv).

    Returns:
        The fifth-order solution at ``t + h``, stacked as ``(q, v)``. Shape (2 nv,).
    """
    n = y.shape[0] // 2
    for i, row in enumerate(DP45_A, start=1):
        y_i = y + h * (row @ stages[:i])
        stages[i, :n] = y_i[n:]
        stages[i, n:] = accel(t + DP45_C[i] * h, y_i[:n], y_i[n:])
    return y_i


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
