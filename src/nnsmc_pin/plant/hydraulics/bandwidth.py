"""Measured torque-tracking bandwidth of the inner loop, on a blocked joint.

Two measures: the step's equivalent first-order bandwidth (:func:`torque_bandwidth`, ``1 / (2 pi
t_63)``; a large step also meets the valve's saturation) and the small-signal frequency response
(:func:`sine_response`, :func:`bandwidth_3db`), both from simulations of the loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plant.hydraulics.linear_analysis import STEP_ACCURACY
from nnsmc_pin.plant.hydraulics.plant import HydraulicPlant
from nnsmc_pin.plant.runge_kutta import rk4_state_step
from nnsmc_pin.validation import check_scalar

Vector = NDArray[np.float64]


def blocked_response(
    plant: HydraulicPlant,
    q: Vector,
    joint: int,
    command: Callable[[float], float],
    duration: float = 0.1,
    h: float = 1e-5,
) -> tuple[Vector, Vector]:
    """Delivered torque [N m] of ``joint`` while its torque command moves by ``command(t)`` [N m].

    The arm is blocked at ``q`` (``v = 0`` held: the joints do not move) and starts holding its
    gravity torque; from ``t = 0`` the command of ``joint`` is that torque plus ``command(t)``,
    evaluated at every RK4 stage. RK4 with step ``h`` [s]
    (:func:`~nnsmc_pin.plant.runge_kutta.rk4_state_step`, the one RK4).

    Returns:
        ``(t [s], tau_joint [N m])``, shape (steps + 1,) each.

    Raises:
        ConfigurationError: A joint out of range, a bad ``duration`` or ``h``, or an ``h`` too
            long for the bench's fastest mode (``h |lambda| > 0.5``, as
            :func:`.linear_analysis.choose_substeps`).
    """
    n = plant.nv
    joint = check_scalar(joint, "joint", integer=True, minimum=0, below=n)
    if not (duration > 0.0 and math.isfinite(duration) and h > 0.0 and h <= duration):
        raise ConfigurationError(
            f"duration and h must be finite with 0 < h <= duration [s], got {duration!r} and {h!r}."
        )
    plant.reset(q, np.zeros(n))
    x = plant.state.copy()
    hold = plant.tau_ref.copy()
    fastest = abs(plant.fastest_eigenvalue(x, hold))
    if h * fastest > STEP_ACCURACY:
        raise ConfigurationError(
            f"h = {h:g} s is too long for this bench's fastest mode ({fastest:.4g} 1/s): RK4 wants "
            f"h |lambda| <= {STEP_ACCURACY}; use h <= {STEP_ACCURACY / fastest:.3g} s."
        )
    blocked = np.ones(x.size)
    blocked[: 2 * n] = 0.0  # q and v frozen

    def f(t: float, x: Vector) -> Vector:
        tau_ref = hold.copy()
        tau_ref[joint] += command(t)
        return plant.rhs(x, tau_ref) * blocked

    steps = int(round(duration / h))
    t = np.arange(steps + 1, dtype=float) * h
    torque = np.empty(steps + 1)
    torque[0] = plant.terms(x, hold).torque[joint]
    for i in range(steps):
        x = rk4_state_step(f, float(t[i]), x, h)
        torque[i + 1] = plant.terms(x, hold).torque[joint]
    return t.astype(np.float64), torque


def blocked_step_response(
    plant: HydraulicPlant, q: Vector, joint: int, step: float, duration: float = 0.1, h: float = 1e-5
) -> tuple[Vector, Vector]:
    """:func:`blocked_response` to a command step of ``step`` [N m] at ``t = 0``."""
    return blocked_response(plant, q, joint, lambda t: step, duration, h)


def sine_response(
    plant: HydraulicPlant,
    q: Vector,
    joint: int,
    frequency: float,
    amplitude: float = 0.2,
    cycles: int = 8,
    h: float = 1e-4,
) -> complex:
    """Measured gain ``tau / tau*`` [-] of ``joint``, blocked at ``q``, for a sinusoidal command.

    The command moves by ``amplitude sin(2 pi f t)`` [N m] (:func:`blocked_response`, step ``h``
    [s]); the delivered torque's first harmonic is fitted by least squares (with an offset and a
    drift) over the second half of ``cycles`` periods, after the start transient. Returns the
    complex ratio of that harmonic to the command's: its modulus is the gain, its angle the phase.

    Why a simulation and not the linearized loop: at the centred spool the inner loop's flow
    inverse and the valve's flows switch edges with the signs of the command and of the spool,
    which the spool's lag puts at different instants. With unequal edges (a joint holding a load)
    the loop is then not smooth at its operating point, and a Jacobian misses the small-signal
    gain by 12 % at joint 2's -3 dB point.

    Raises:
        ConfigurationError: A bad ``frequency``, ``amplitude`` or ``cycles``, or as
            :func:`blocked_response`.
    """
    frequency = check_scalar(
        frequency, "frequency", positive=True, unit="Hz", what="a finite number > 0"
    )
    amplitude = check_scalar(
        amplitude, "amplitude", nonzero=True, unit="N m", what="a finite nonzero torque"
    )
    cycles = check_scalar(
        cycles, "cycles", integer=True, minimum=2, hint="The fit uses the second half."
    )
    omega = 2.0 * math.pi * frequency
    t, torque = blocked_response(
        plant, q, joint, lambda t: amplitude * math.sin(omega * t), cycles / frequency, h
    )
    late = t >= 0.5 * cycles / frequency
    tt = t[late]
    basis = np.column_stack((np.sin(omega * tt), np.cos(omega * tt), np.ones_like(tt), tt))
    (sine, cosine, _, _), *_ = np.linalg.lstsq(basis, torque[late], rcond=None)
    return complex(sine, cosine) / amplitude


def bandwidth_3db(
    plant: HydraulicPlant,
    q: Vector,
    joint: int,
    low: float = 5.0,
    high: float = 200.0,
    tolerance: float = 0.02,
) -> float:
    """The -3 dB tracking bandwidth [Hz] of ``joint``'s torque loop: ``|tau / tau*| = 1 / sqrt(2)``.

    Relative to the command, not to the static gain: the loop's purpose is ``tau = tau*``.
    Bisection in log frequency on :func:`sine_response` between ``low`` and ``high`` [Hz] (which
    must straddle the crossing) to a relative ``tolerance``. Assumes one crossing.

    Raises:
        ConfigurationError: Bad ``low``, ``high`` or ``tolerance``, or the gain does not cross
            -3 dB between ``low`` and ``high``.
    """
    if not (0.0 < low < high and math.isfinite(high) and tolerance > 0.0):
        raise ConfigurationError(
            f"bandwidth_3db needs 0 < low < high [Hz] and tolerance > 0, got low={low!r}, "
            f"high={high!r}, tolerance={tolerance!r}."
        )
    half_power = 1.0 / math.sqrt(2.0)

    def above(f: float) -> bool:
        return abs(sine_response(plant, q, joint, f)) >= half_power

    if not above(low) or above(high):
        raise ConfigurationError(
            f"The torque loop of joint {joint + 1} does not cross -3 dB between {low:g} and "
            f"{high:g} Hz; widen [low, high]."
        )
    while high / low > 1.0 + tolerance:
        middle = math.sqrt(low * high)
        low, high = (middle, high) if above(middle) else (low, middle)
    return math.sqrt(low * high)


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
