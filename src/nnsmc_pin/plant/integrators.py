"""Integration of the second-order joint dynamics ``qddot = a(t, q, qdot)``.

Two one-step schemes on the state ``(q, qdot)``, written for fixed-base robots with 1-DoF joints
(``nq == nv``, which :class:`RobotModel` enforces), so ``q`` integrates as a plain vector:

* the classical fourth-order Runge-Kutta method (:func:`~.runge_kutta.rk4_step`,
  :class:`FixedStepRK4`);
* the Dormand-Prince 5(4) pair with first-same-as-last and step-size control
  (:func:`~.runge_kutta.dp45_step`, :class:`~.dormand_prince.DormandPrince45`), the method of
  MATLAB's ``ode45`` and Simulink's default variable-step solver.

The simulator advances the plant one control period at a time with :meth:`advance`. An integrator
restarts at a control instant where the adapted weights or the payload change; only
:class:`~.dormand_prince.DormandPrince45` with ``restart="at_jumps"`` steps across the others
(:meth:`Integrator.restarts`).

Linear stability on the real axis: RK4 needs ``h |lambda| < 2.785``, DP5 ``h |lambda| < 3.307``. A
closed loop evaluated inside the integrator with a damping pole ``lambda = -K / M_ii`` is stiff
where ``M_ii`` is small; the step-size control of :class:`~.dormand_prince.DormandPrince45` then
settles near that limit by itself (rejecting the steps that would go unstable), and takes steps as
long as the control period elsewhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plant.runge_kutta import Acceleration, rk4_step
from nnsmc_pin.plant.step_control import StepControl, StepControlSpec, error_norm
from nnsmc_pin.validation import check_scalar

Vector = NDArray[np.float64]


@dataclass
class IntegrationStats:
    """Work done by an integrator since its last :meth:`reset`.

    Attributes:
        accepted: Accepted steps.
        rejected: Steps rejected by the error control.
        evaluations: Calls of the acceleration function, besides one per restart.
        restarts: Starts from a given state and acceleration, each after one call of the
            acceleration function by the simulator.
        smallest_step: Shortest accepted step [s] (``inf`` before the first step).
        largest_step: Longest accepted step [s].
    """

    accepted: int = 0
    rejected: int = 0
    evaluations: int = 0
    restarts: int = 0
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

    def restarts(self, jump: bool) -> bool:
        """Whether to restart at a control instant, given whether the closed loop jumps there."""

    def advance(
        self,
        accel: Acceleration,
        t: float,
        t_end: float,
        q: Vector,
        v: Vector,
        a: Vector | None,
        payload: object = None,
        *,
        restart: bool = True,
        stop_at: float | None = None,
    ) -> tuple[Vector, Vector]:
        """Integrate from ``t`` to ``t_end`` [s], given ``a = accel(t, q, v)``; return ``(q, v)``.

        ``payload`` is the plant's payload mass over the interval (a method that keeps a Jacobian
        refreshes it when the mass changes; the explicit methods ignore it). ``restart`` is
        :meth:`restarts` at ``t``, and ``stop_at`` [s] the next instant >= ``t_end`` where it is
        true (``t_end`` when None): a method that always restarts ignores both, and ``a`` is None
        only where it does not restart.
        """


@dataclass(frozen=True)
class RK4Spec:
    """The kernel record of :class:`FixedStepRK4` (``integrators_spec.hpp``): its step [s]."""

    step: float


@dataclass(frozen=True)
class ErrorControlSpec:
    """The kernel record of the adaptive methods' step-size control (``integrators_spec.hpp``).

    The fields of :class:`ErrorControlledIntegrator`, ``atol`` as its pair ``atol_q`` [rad],
    ``atol_v`` [rad/s], and ``first_step`` 0 for the first interval's length.
    """

    rtol: float
    atol_q: float
    atol_v: float
    first_step: float
    min_step: float
    max_step: float
    safety: float
    min_factor: float
    max_factor: float
    max_rejections: int


class FixedStepRK4:
    """RK4 with a fixed step that divides the control period.

    Args:
        step: Integration step [s], > 0.
    """

    name = "rk4"

    def __init__(self, step: float):
        self.step = check_scalar(step, "RK4 step", positive=True, unit="s", what="a positive number")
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

    def restarts(self, jump: bool) -> bool:
        """Always: a fixed step that divides the period starts at every control instant."""
        return True

    def advance(
        self,
        accel: Acceleration,
        t: float,
        t_end: float,
        q: Vector,
        v: Vector,
        a: Vector | None,
        payload: object = None,
        *,
        restart: bool = True,
        stop_at: float | None = None,
    ) -> tuple[Vector, Vector]:
        """Integrate from ``t`` to ``t_end`` [s] in equal steps of about :attr:`step`."""
        count = max(1, round((t_end - t) / self.step))
        h = (t_end - t) / count
        for i in range(count):
            q, v = rk4_step(accel, t + i * h, q, v, h, a if i == 0 else None)
        stats = self.stats
        stats.restarts += 1
        stats.accepted += count
        stats.evaluations += 4 * count - 1
        stats.smallest_step = min(stats.smallest_step, h)
        stats.largest_step = max(stats.largest_step, h)
        return q, v

    def kernel_spec(self) -> RK4Spec:
        """What the kernel's ``integrators.hpp`` runs (:mod:`nnsmc_pin.boundary`)."""
        return RK4Spec(step=self.step)


class ErrorControlledIntegrator:
    """Error-per-step control shared by the adaptive methods, Dormand-Prince 5(4) and ROS2.

    The rule is :mod:`.step_control`'s (the bench's error-controlled steps use it too), with the
    error norm over the ``2 nv`` components of ``(q, qdot)`` and the exponent ``-1 / (order of
    the error estimate + 1)``. The step size carries over from one ``advance`` to the next. The
    kernel's ``integrators.hpp`` has the same rules.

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

    def error_control_spec(self) -> ErrorControlSpec:
        """The kernel record of this method's step-size control (a subclass's record holds it)."""
        atol_q, atol_v = self.atol
        return ErrorControlSpec(
            rtol=self.rtol,
            atol_q=atol_q,
            atol_v=atol_v,
            first_step=self.first_step or 0.0,
            min_step=self.min_step,
            max_step=self.max_step,
            safety=self.safety,
            min_factor=self.min_factor,
            max_factor=self.max_factor,
            max_rejections=self.max_rejections,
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
            check_scalar(
                value,
                f"{method} {name}",
                above=low,
                maximum=None if high == math.inf else high,
                finite=False,
                what=f"a number in ({low}, {high}]",
            )
        if not min_step < max_step:
            raise ConfigurationError(
                f"{method} needs min_step < max_step, got {min_step} and {max_step} s."
            )
        check_scalar(max_rejections, f"{method} max_rejections", integer=True, minimum=1)
        self.rtol = float(rtol)
        self.atol = (float(atol_pair[0]), float(atol_pair[1]))
        self.first_step = None if first_step is None else float(first_step)
        self.min_step, self.max_step = float(min_step), float(max_step)
        self.safety, self.min_factor = float(safety), float(min_factor)
        self.max_factor = float(max_factor)
        self.max_rejections = max_rejections
        self.control = StepControl(
            StepControlSpec(self.safety, self.min_factor, self.max_factor),
            self.error_exponent,
            self.max_step,
        )
        self.stats = IntegrationStats()

    def check_period(self, dt: float) -> None:
        """Any control period [s] will do."""

    def restarts(self, jump: bool) -> bool:
        """Whether to restart at a control instant (``jump``: the closed loop jumps there); always."""
        return True

    def _first_step(self, t: float, t_end: float) -> float:
        """The carried step, or the interval's length before the first step, within max_step."""
        return self.control.first(self._h, t_end - t)

    @staticmethod
    def _fit(h: float, remaining: float) -> tuple[float, bool]:
        """The step to try with ``remaining`` [s] left to the control instant; whether it ends there."""
        return StepControl.fit(h, remaining)

    def _scaled_error(self, error: Vector, y: Vector, y_new: Vector) -> tuple[float, Vector]:
        """The RMS norm of the scaled error (NaN for a non-finite step) and the scaled error."""
        n = y.shape[0] // 2
        return error_norm(error, y, y_new, np.repeat(self.atol, n), self.rtol)

    def _accepted(self, h: float, wanted: float, norm: float, rejections: int) -> float:
        """Record an accepted step ``h`` (``wanted`` before fitting it); return the next step."""
        stats = self.stats
        stats.accepted += 1
        stats.smallest_step = min(stats.smallest_step, h)
        stats.largest_step = max(stats.largest_step, h)
        return self.control.accepted(h, wanted, norm, rejections)

    def _rejected(self, h: float, norm: float) -> float:
        """Record a rejected step ``h``; return the step to try instead."""
        self.stats.rejected += 1
        return self.control.rejected(h, norm)

    def _gives_up(self, h: float, rejections: int) -> bool:
        """Whether the step ``h`` to try next is too short, or too many tries were rejected."""
        return h < self.min_step or rejections >= self.max_rejections

    def _why(self, h: float, rejections: int) -> str:
        """Why the control gave up, for the divergence message."""
        if h < self.min_step:
            return f"the step fell to {h:.3g} s, below min_step={self.min_step:g} s"
        return f"{rejections} steps in a row were rejected (max_rejections={self.max_rejections})"
