"""Integration of the second-order joint dynamics ``qddot = a(t, q, qdot)``.

Two one-step schemes on the state ``(q, qdot)``, written for fixed-base robots with 1-DoF joints
(``nq == nv``, which :class:`RobotModel` enforces), so ``q`` integrates as a plain vector:

* the classical fourth-order Runge-Kutta method (:func:`rk4_step`, :class:`FixedStepRK4`);
* the Dormand-Prince 5(4) pair with first-same-as-last and step-size control
  (:func:`dp45_step`, :class:`DormandPrince45`), the method of MATLAB's ``ode45`` and Simulink's
  default variable-step solver.

The simulator advances the plant one control period at a time with :meth:`advance`, so an
integrator never steps across a control instant, where the adapted weights and the payload may
change.

Linear stability on the real axis: RK4 needs ``h |lambda| < 2.785``, DP5 ``h |lambda| < 3.307``.
A closed loop evaluated inside the integrator with a damping pole ``lambda = -K / M_ii`` is
stiff where ``M_ii`` is small; the step-size control of :class:`DormandPrince45` then settles
near that limit by itself (rejecting the steps that would go unstable), and takes steps as long
as the control period elsewhere.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError
from nnsmc_pin.schema import (
    REQUIRED,
    Key,
    Source,
    Table,
    Variant,
    array,
    check_value,
    choice,
    integer,
    number,
)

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
    ``hydraulics/plant.hpp``), whose pressures and spools are states without a second-order form.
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


@dataclass
class IntegrationStats:
    """Work done by an integrator since its last :meth:`reset`.

    Attributes:
        accepted: Accepted steps.
        rejected: Steps rejected by the error control.
        evaluations: Calls of the acceleration function.
        smallest_step: Shortest accepted step [s] (``inf`` before the first step).
        largest_step: Longest accepted step [s].
    """

    accepted: int = 0
    rejected: int = 0
    evaluations: int = 0
    smallest_step: float = math.inf
    largest_step: float = 0.0


class Integrator(Protocol):
    """What the simulator needs from a continuous-mode integrator."""

    name: str
    stats: IntegrationStats

    def check_period(self, dt: float) -> None:
        """Raise :class:`ConfigurationError` if the integrator cannot advance by ``dt`` [s]."""

    def reset(self) -> None:
        """Forget the carried step size and zero :attr:`stats`."""

    def advance(
        self,
        accel: Acceleration,
        t: float,
        t_end: float,
        q: Vector,
        v: Vector,
        a: Vector,
        payload: object = None,
    ) -> tuple[Vector, Vector]:
        """Integrate from ``t`` to ``t_end`` [s], given ``a = accel(t, q, v)``; return ``(q, v)``.

        ``payload`` is the plant's payload mass over the interval (a method that keeps a Jacobian
        refreshes it when the mass changes; the explicit methods ignore it).
        """


@dataclass(frozen=True)
class IntegratorSpec:
    """The kernel record of an integrator (``integrators.hpp``, ``rosenbrock.hpp``), named by ``method``.

    The fields another method does not read are None.
    """

    method: str
    step: float | None
    rtol: float | None
    atol_q: float | None
    atol_v: float | None
    first_step: float | None
    min_step: float | None
    max_step: float | None
    safety: float | None
    min_factor: float | None
    max_factor: float | None
    max_rejections: int | None
    jacobian_every: int | None


class FixedStepRK4:
    """RK4 with a fixed step that divides the control period.

    Args:
        step: Integration step [s], > 0.
    """

    name = "rk4"

    def __init__(self, step: float):
        if (
            isinstance(step, bool)
            or not isinstance(step, (int, float))
            or not (math.isfinite(step) and step > 0.0)
        ):
            raise ConfigurationError(f"RK4 step must be a positive number [s], got {step!r}.")
        self.step = float(step)
        self.stats = IntegrationStats()

    def __repr__(self) -> str:
        return f"FixedStepRK4(step={self.step})"

    def check_period(self, dt: float) -> None:
        """Raise unless ``dt`` [s] is a whole multiple of :attr:`step`."""
        count = round(dt / self.step)
        if count < 1 or not math.isclose(count * self.step, dt, rel_tol=1e-9):
            raise ConfigurationError(
                f"The control period dt={dt} s must be a whole multiple of the RK4 step "
                f"{self.step} s (got {dt / self.step:.6g} steps); choose step = dt / N."
            )

    def reset(self) -> None:
        """Zero :attr:`stats`."""
        self.stats = IntegrationStats()

    def advance(
        self,
        accel: Acceleration,
        t: float,
        t_end: float,
        q: Vector,
        v: Vector,
        a: Vector,
        payload: object = None,
    ) -> tuple[Vector, Vector]:
        """Integrate from ``t`` to ``t_end`` [s] in equal steps of about :attr:`step`."""
        count = max(1, round((t_end - t) / self.step))
        h = (t_end - t) / count
        for i in range(count):
            q, v = rk4_step(accel, t + i * h, q, v, h, a if i == 0 else None)
        stats = self.stats
        stats.accepted += count
        stats.evaluations += 4 * count - 1
        stats.smallest_step = min(stats.smallest_step, h)
        stats.largest_step = max(stats.largest_step, h)
        return q, v

    def kernel_spec(self) -> IntegratorSpec:
        """What the kernel's ``integrators.hpp`` runs (:mod:`nnsmc_pin.boundary`)."""
        return IntegratorSpec(self.name, self.step, *(None,) * 11)


class ErrorControlledIntegrator:
    """Error-per-step control shared by the adaptive methods (:class:`DormandPrince45`, ROS2).

    A step of size ``h`` is accepted when the RMS over the ``2 nv`` components of ``(q, qdot)`` of
    ``error_i / (atol + rtol max(|y_i|, |y_new_i|))`` is at most 1, Hairer-Norsett-Wanner II.4.
    The next step is ``h min(max_factor, max(min_factor, safety norm^exponent))``, with the
    exponent ``-1 / (order of the error estimate + 1)``, and at most ``h`` right after a rejection.
    The step size carries over from one ``advance`` to the next; a step is shortened to end
    exactly at the control instant, and split into two equal halves when it would otherwise leave
    a sliver shorter than itself. The kernel's ``integrators.hpp`` has the same rules.

    Args:
        rtol: Relative tolerance, > 0.
        atol: Absolute tolerance, > 0: one number for positions [rad] and velocities [rad/s], or
            the pair ``(positions, velocities)``.
        first_step: First step [s]; the first interval's length when None.
        min_step: Smallest admissible step [s]; needing a shorter one raises
            :class:`SimulationDivergedError`.
        max_step: Largest step [s].
        safety: Safety factor of the step-size update, in (0, 1).
        min_factor: Smallest step-size ratio between two steps, in (0, 1).
        max_factor: Largest step-size ratio between two steps, > 1.
        max_rejections: Consecutive rejections tolerated before giving up, >= 1.
    """

    error_exponent: float
    """``-1 / (q + 1)`` for an error estimate of order ``q``."""
    _h: float | None
    """The step carried to the next ``advance`` [s]."""
    name: str
    """The method's name, a subclass's (``dp45``, ``ros2``)."""

    def error_control_spec(self, jacobian_every: int | None = None) -> IntegratorSpec:
        """The kernel record of this method's step-size control (a subclass names its method)."""
        return IntegratorSpec(
            self.name,
            None,
            self.rtol,
            *self.atol,
            self.first_step or 0.0,
            self.min_step,
            self.max_step,
            self.safety,
            self.min_factor,
            self.max_factor,
            self.max_rejections,
            jacobian_every,
        )

    def __init__(
        self,
        rtol: float,
        atol: float | tuple[float, float],
        first_step: float | None,
        min_step: float,
        max_step: float,
        safety: float,
        min_factor: float,
        max_factor: float,
        max_rejections: int,
    ):
        method = type(self).__name__
        atol_pair = (
            (atol, atol) if not isinstance(atol, (tuple, list)) or len(atol) != 2 else tuple(atol)
        )
        checks = {
            "rtol": (rtol, 0.0, math.inf),
            "atol (positions)": (atol_pair[0], 0.0, math.inf),
            "atol (velocities)": (atol_pair[1], 0.0, math.inf),
            "min_step": (min_step, 0.0, math.inf),
            "max_step": (max_step, 0.0, math.inf),
            "safety": (safety, 0.0, 1.0),
            "min_factor": (min_factor, 0.0, 1.0),
            "max_factor": (max_factor, 1.0, math.inf),
        }
        if first_step is not None:
            checks["first_step"] = (first_step, 0.0, math.inf)
        for name, (value, low, high) in checks.items():
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not (low < value <= high and not math.isnan(value))
            ):
                raise ConfigurationError(
                    f"{method} {name} must be a number in ({low}, {high}], got {value!r}."
                )
        if not min_step < max_step:
            raise ConfigurationError(
                f"{method} needs min_step < max_step, got {min_step} and {max_step} s."
            )
        if (
            isinstance(max_rejections, bool)
            or not isinstance(max_rejections, int)
            or (max_rejections < 1)
        ):
            raise ConfigurationError(
                f"{method} max_rejections must be an integer >= 1, got {max_rejections!r}."
            )
        self.rtol = float(rtol)
        self.atol = (float(atol_pair[0]), float(atol_pair[1]))
        self.first_step = None if first_step is None else float(first_step)
        self.min_step, self.max_step = float(min_step), float(max_step)
        self.safety, self.min_factor = float(safety), float(min_factor)
        self.max_factor = float(max_factor)
        self.max_rejections = max_rejections
        self.stats = IntegrationStats()

    def check_period(self, dt: float) -> None:
        """Any control period [s] will do."""

    def _first_step(self, t: float, t_end: float) -> float:
        """The carried step, or the interval's length before the first step, within max_step."""
        return min(self._h or (t_end - t), self.max_step)

    @staticmethod
    def _fit(h: float, remaining: float) -> tuple[float, bool]:
        """The step to try with ``remaining`` [s] left to the control instant; whether it ends there."""
        if h >= remaining * (1.0 - 1e-12):
            return remaining, True
        return (0.5 * remaining if h > 0.5 * remaining else h), False

    def _scaled_error(self, error: Vector, y: Vector, y_new: Vector) -> tuple[float, Vector]:
        """The RMS norm of the scaled error (NaN for a non-finite step) and the scaled error."""
        n = y.shape[0] // 2
        scale = np.repeat(self.atol, n) + self.rtol * np.maximum(np.abs(y), np.abs(y_new))
        ratio = error / scale
        return math.sqrt(float(ratio @ ratio) / y.shape[0]), ratio

    def _accepted(self, h: float, wanted: float, norm: float, rejections: int) -> float:
        """Record an accepted step ``h`` (``wanted`` before fitting it); return the next step."""
        stats = self.stats
        stats.accepted += 1
        stats.smallest_step = min(stats.smallest_step, h)
        stats.largest_step = max(stats.largest_step, h)
        factor = (
            self.max_factor
            if norm == 0.0
            else min(self.max_factor, max(self.min_factor, self.safety * norm**self.error_exponent))
        )
        if rejections:
            factor = min(factor, 1.0)
        # A step shortened to reach the control instant says little about the step allowed.
        h_next = h * factor
        if h < wanted and factor >= 1.0:
            h_next = max(h_next, wanted)
        return min(h_next, self.max_step)

    def _rejected(self, h: float, norm: float) -> float:
        """Record a rejected step ``h``; return the step to try instead."""
        self.stats.rejected += 1
        return h * (
            self.min_factor
            if not math.isfinite(norm)
            else max(self.min_factor, self.safety * norm**self.error_exponent)
        )

    def _gives_up(self, h: float, rejections: int) -> bool:
        """Whether the step ``h`` to try next is too short, or too many tries were rejected."""
        return h < self.min_step or rejections >= self.max_rejections

    def _why(self, h: float, rejections: int) -> str:
        """Why the control gave up, for the divergence message."""
        if h < self.min_step:
            return f"the step fell to {h:.3g} s, below min_step={self.min_step:g} s"
        return f"{rejections} steps in a row were rejected (max_rejections={self.max_rejections})"


class DormandPrince45(ErrorControlledIntegrator):
    """Dormand-Prince 5(4) with FSAL and error-per-step control (local extrapolation).

    The step-size control is :class:`ErrorControlledIntegrator`'s with the exponent -1/5 of the
    embedded fourth-order estimate.

    The defaults come from a convergence study on paper-sim (see ``tests/test_integrators.py``
    and ``tests/test_simulation.py``): at ``rtol = 1e-7, atol = (1e-9, 1e-6)`` (1e-9 rad on
    positions, 1e-6 rad/s on velocities) the tracking RMSE of every joint differs from a tenfold
    tighter run by well under 1 %, at about the cost of one step per 1 ms control period away
    from the vertical pose. The arguments are :class:`ErrorControlledIntegrator`'s.
    """

    name = "dp45"
    error_exponent = -0.2

    def __init__(
        self,
        rtol: float = 1e-7,
        atol: float | tuple[float, float] = (1e-9, 1e-6),
        *,
        first_step: float | None = None,
        min_step: float = 1e-9,
        max_step: float = math.inf,
        safety: float = 0.9,
        min_factor: float = 0.2,
        max_factor: float = 10.0,
        max_rejections: int = 50,
    ):
        super().__init__(
            rtol, atol, first_step, min_step, max_step, safety, min_factor, max_factor, max_rejections
        )
        self.reset()

    def kernel_spec(self) -> IntegratorSpec:
        """What the kernel's ``integrators.hpp`` runs (:mod:`nnsmc_pin.boundary`)."""
        return self.error_control_spec()

    def __repr__(self) -> str:
        return (
            f"DormandPrince45(rtol={self.rtol}, atol={self.atol}, min_step={self.min_step}, "
            f"max_step={self.max_step})"
        )

    def reset(self) -> None:
        """Forget the carried step size and zero :attr:`stats`."""
        self.stats = IntegrationStats()
        self._h = self.first_step
        self._stages: Vector | None = None

    def advance(
        self,
        accel: Acceleration,
        t: float,
        t_end: float,
        q: Vector,
        v: Vector,
        a: Vector,
        payload: object = None,
    ) -> tuple[Vector, Vector]:
        """Integrate from ``t`` to ``t_end`` [s] with as many accepted steps as the tolerance needs.

        Args:
            accel: Joint acceleration, continuous in ``(t, q, v)`` on ``[t, t_end]``.
            t: Start time [s].
            t_end: End time [s], > ``t``.
            q: Joint positions at ``t`` [rad]. Shape (nv,).
            v: Joint velocities at ``t`` [rad/s]. Shape (nv,).
            a: ``accel(t, q, v)`` [rad/s^2]. Shape (nv,).
            payload: The plant's payload mass (unused by this explicit method).

        Returns:
            New arrays ``(q, v)`` at ``t_end``.

        Raises:
            SimulationDivergedError: The step fell below ``min_step`` or was rejected
                ``max_rejections`` times in a row.
        """
        n = q.shape[0]
        stages = self._stages
        if stages is None or stages.shape[1] != 2 * n:
            stages = self._stages = np.empty((7, 2 * n))
        y = np.concatenate((q, v))
        stages[0, :n] = v
        stages[0, n:] = a
        h = self._first_step(t, t_end)
        rejections = 0
        while True:
            wanted = h
            h, last = self._fit(h, t_end - t)
            y_i = dp45_stages(accel, t, y, h, stages)
            self.stats.evaluations += 6
            norm, ratio = self._scaled_error(h * (DP45_E @ stages), y, y_i)
            if norm <= 1.0:  # NaN is rejected
                h_next = self._accepted(h, wanted, norm, rejections)
                t = t_end if last else t + h
                y = y_i
                stages[0] = stages[6]
                h, rejections = h_next, 0
                if last:
                    self._h = h
                    return y[:n].copy(), y[n:].copy()
                continue
            rejections += 1
            tried, h = h, self._rejected(h, norm)
            if self._gives_up(h, rejections):
                raise self.divergence_error(t, tried, h, norm, rejections, y, ratio, stages)

    def divergence_error(
        self,
        t: float,
        tried: float,
        h: float,
        norm: float,
        rejections: int,
        y: Vector,
        ratio: Vector,
        stages: Vector,
    ) -> SimulationDivergedError:
        """The error to raise when the step-size control fails: where, in which joint, and why."""
        n = y.shape[0] // 2
        worst = int(np.argmax(np.where(np.isfinite(ratio), np.abs(ratio), np.inf)))
        joint, signal = worst % n, ("q" if worst < n else "qdot")
        why = self._why(h, rejections)
        bad = ~np.all(np.isfinite(stages[1:, n:]), axis=1)
        if bad.any():
            stage = 1 + int(np.argmax(bad))
            joint = int(np.argmax(~np.isfinite(stages[stage, n:])))
            signal = "qddot"
            hint = (
                f"The acceleration of joint {joint + 1} is not finite at t = "
                f"{t + DP45_C[stage] * tried:.9g} s: check the torque for NaN or inf there."
            )
        else:
            hint = (
                "The closed loop is blowing up or is discontinuous in the state: lower the gains, "
                "or loosen rtol/atol."
            )
        return SimulationDivergedError(
            f"Simulation diverged at t = {t:.6g} s in joint {joint + 1}: the Dormand-Prince error "
            f"control failed ({why}; scaled error {norm:.3g}). State: q = {y[:n]}, "
            f"qdot = {y[n:]}. {hint}",
            time=t,
            joint=joint,
            signal=signal,
        )


INTEGRATORS = ("dp45", "rk4", "ros2")
"""Names accepted by :func:`integrator_from_table`."""


def _tolerances(method: str, rtol: float, atol: tuple[float, float], max_factor: float) -> Table:
    return Table(
        (
            Key("method", choice(*INTEGRATORS), method, doc="the integration method"),
            Key("rtol", number(positive=True), rtol, doc="relative tolerance"),
            Key(
                "atol",
                array(1, positive=True, scalar=True),
                list(atol),
                "rad, rad/s",
                "absolute tolerance: one number, or [positions, velocities]",
            ),
            Key("first_step", number(positive=True), None, "s", "first trial step", "automatic"),
            Key("min_step", number(positive=True), 1e-9, "s", "smallest step before failing"),
            Key("max_step", number(positive=True, finite=False), math.inf, "s", "largest step"),
            Key("safety", number(positive=True), 0.9, doc="factor on the optimal step"),
            Key("min_factor", number(positive=True), 0.2, doc="smallest step change factor"),
            Key("max_factor", number(positive=True), max_factor, doc="largest step change factor"),
            Key("max_rejections", integer(1), 50, doc="rejections in a row before failing"),
        )
        + (
            (Key("jacobian_every", integer(1), 10, doc="accepted steps per Jacobian refresh"),)
            if method == "ros2"
            else ()
        ),
        f"{method.upper()} with error control.",
    )


INTEGRATOR_SCHEMA = Variant(
    "method",
    {
        "dp45": _tolerances("dp45", 1e-7, (1e-9, 1e-6), 10.0),
        "ros2": _tolerances("ros2", 1e-4, (1e-6, 1e-3), 5.0),
        "rk4": Table(
            (
                Key("method", choice(*INTEGRATORS), "rk4", doc="the integration method"),
                Key("step", number(positive=True), REQUIRED, "s", "the fixed step"),
            ),
            "Classical Runge-Kutta with a fixed step.",
        ),
    },
    "dp45",
    "Continuous-mode integrator.",
)
"""The ``[integrator]`` table: ``method`` and that method's options."""


def integrator_from_table(table: Mapping[str, object], source: Source | None = None) -> Integrator:
    """Build an integrator from a scenario's ``[integrator]`` table (:data:`INTEGRATOR_SCHEMA`).

    ``method = "dp45"`` (the default) takes the keyword arguments of :class:`DormandPrince45`,
    ``method = "ros2"`` those of :class:`~nnsmc_pin.plant.rosenbrock.Rosenbrock2`;
    ``method = "rk4"`` needs ``step`` [s].

    Raises:
        SchemaError: Unknown method or key, or an invalid value.
    """
    options = check_value(dict(table), INTEGRATOR_SCHEMA, source or Source(), (), "integrator")
    method = options.pop("method")
    if method == "rk4":
        return FixedStepRK4(options["step"])
    atol = np.asarray(options["atol"], dtype=float)
    options["atol"] = float(atol) if atol.ndim == 0 else tuple(float(x) for x in atol)
    if method == "ros2":
        from nnsmc_pin.plant.rosenbrock import Rosenbrock2

        return Rosenbrock2(**options)
    return DormandPrince45(**options)
