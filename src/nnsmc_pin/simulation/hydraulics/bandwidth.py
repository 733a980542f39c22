"""Measured torque-tracking bandwidth of the inner loop, on a blocked joint."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.simulation.hydraulics.plant import HydraulicPlant

Vector = NDArray[np.float64]


def blocked_step_response(
    plant: HydraulicPlant, q: Vector, joint: int, step: float, duration: float = 0.1, h: float = 1e-5
) -> tuple[Vector, Vector]:
    """Delivered torque [N m] of ``joint`` after a torque-command step of ``step`` [N m].

    The arm is blocked at ``q`` (``v = 0`` held: the joints do not move) and starts holding its
    gravity torque; the command steps by ``step`` on ``joint`` at ``t = 0``. RK4 with step ``h``.

    Returns:
        ``(t [s], tau_joint [N m])``, shape (steps + 1,) each.
    """
    plant.reset(q, np.zeros(plant.nv))
    x = plant.state.copy()
    tau_ref = plant.tau_ref.copy()
    tau_ref[joint] += step
    n = plant.nv
    blocked = np.ones(x.size)
    blocked[: 2 * n] = 0.0  # q and v frozen

    def f(x: Vector) -> Vector:
        return plant.rhs(x, tau_ref) * blocked

    steps = int(round(duration / h))
    t = np.arange(steps + 1, dtype=float) * h
    torque = np.empty(steps + 1)
    torque[0] = plant.terms(x, tau_ref).torque[joint]
    for i in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        torque[i + 1] = plant.terms(x, tau_ref).torque[joint]
    return t.astype(np.float64), torque


def torque_bandwidth(
    plant: HydraulicPlant,
    q: Vector,
    joint: int,
    step: float,
    duration: float = 0.1,
    h: float = 1e-5,
) -> float:
    """Bandwidth [Hz] of the torque loop on a blocked joint: ``1 / (2 pi t_63)`` of a step.

    ``t_63`` is the time the delivered torque takes to cover 63.2 % of the step, which for a
    first-order loop is its time constant; for the real loop (spool lag, flow nonlinearity) it is
    the equivalent first-order bandwidth. ``duration`` [s] and ``h`` [s] as for
    :func:`blocked_step_response`; see :func:`step_bandwidth`.
    """
    t, torque = blocked_step_response(plant, q, joint, step, duration, h)
    return step_bandwidth(t, torque, step)


def step_bandwidth(t: Vector, torque: Vector, step: float) -> float:
    """Equivalent first-order bandwidth [Hz] of a torque step response: ``1 / (2 pi t_63)``.

    Args:
        t: Times [s] from the step, shape (k,).
        torque: Delivered torque [N m], shape (k,); ``torque[0]`` is the value before the step.
        step: Size of the commanded step [N m].

    Returns:
        The bandwidth, or 0 when the response never covers 63.2 % of the step within ``t``.
    """
    target = torque[0] + (1.0 - math.exp(-1.0)) * step
    reached = np.flatnonzero((torque - target) * np.sign(step) >= 0.0)
    if reached.size == 0:
        return 0.0
    return 1.0 / (2.0 * math.pi * float(t[reached[0]]))
