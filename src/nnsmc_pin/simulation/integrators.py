"""Fixed-step integration of the second-order joint dynamics ``qddot = a(t, q, qdot)``.

The scheme is the classical fourth-order Runge-Kutta method (RK4) on the state ``(q, qdot)``. It
is written for fixed-base robots with 1-DoF joints (``nq == nv``, which :class:`RobotModel`
enforces), so ``q`` integrates as a plain vector.

RK4's global error is O(h^4) for smooth right-hand sides. Its linear stability limit on the real
axis is ``h |lambda| < 2.785``: a closed loop evaluated inside the integrator (continuous mode)
with a damping pole ``lambda = -K / M_ii`` needs ``h < 2.785 M_ii / K``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]

Acceleration = Callable[[float, Vector, Vector], Vector]
"""``accel(t, q, v) -> qddot``: joint acceleration [rad/s^2] at time ``t`` [s]. Shape (nv,)."""

RK4_STABILITY_LIMIT = 2.785293563405282
"""Largest ``h |lambda|`` for which RK4 is stable on a real negative eigenvalue ``lambda``."""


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
