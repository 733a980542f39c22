"""The Dormand-Prince 5(4) integrator with first-same-as-last and error-per-step control.

The method of MATLAB's ``ode45`` and Simulink's default variable-step solver, on the stages of
:func:`~.runge_kutta.dp45_stages` and the step-size rules of
:class:`~.integrators.ErrorControlledIntegrator`; the kernel's twin is ``integrators.hpp``.

Restarts. The simulator advances the plant one control period at a time. With
``restart="at_jumps"`` (the default) it restarts only at the instants where the closed loop jumps
(:meth:`DormandPrince45.restarts`: an adapting controller's update, a payload change, the run's
start and end); elsewhere the steps run across the instants under the error control alone,
first-same-as-last carries on, and the state at an instant comes from the dense output
(:func:`~.runge_kutta.dp45_interpolate`), so a period costs a fraction of a step instead of a full
one. With ``restart="each_instant"`` every period starts afresh from the logged state, with a step
that ends exactly at the next instant. On paper-sim the two give every published RMSE to 8.5e-6
relative or closer (PD, PD+G and SMC; the adapting laws restart at every instant either way),
with 0.58, 2.7 and 1.9 closed-loop evaluations per 1 ms period instead of 7.2, 9.0 and 8.1
(``benchmarks/bench_step.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError, StateError
from nnsmc_pin.plant.integrators import ErrorControlledIntegrator, ErrorControlSpec, IntegrationStats
from nnsmc_pin.plant.runge_kutta import (
    DP45_C,
    DP45_EXPONENT,
    Acceleration,
    dp45_dense_output,
    dp45_error,
    dp45_interpolate,
    dp45_stages,
    joint_rate,
)

Vector = NDArray[np.float64]


class DormandPrinceRestart(StrEnum):
    """Where :class:`DormandPrince45` restarts, named as the kernel's ``DormandPrinceRestart``."""

    EACH_INSTANT = "each_instant"
    AT_JUMPS = "at_jumps"


RESTARTS = tuple(member.value for member in DormandPrinceRestart)
"""Where :class:`DormandPrince45` restarts: at every control instant, or where the closed loop jumps."""


@dataclass(frozen=True)
class DormandPrinceSpec:
    """The kernel record of :class:`DormandPrince45` (``integrators_spec.hpp``).

    Its step-size control, and where it restarts.
    """

    control: ErrorControlSpec
    restart: DormandPrinceRestart


class DormandPrince45(ErrorControlledIntegrator):
    """Dormand-Prince 5(4) with FSAL and error-per-step control (local extrapolation).

    The step-size control is :class:`ErrorControlledIntegrator`'s with the exponent -1/5 of the
    embedded fourth-order estimate.

    The defaults come from a convergence study on paper-sim (see ``tests/test_integrators.py``
    and ``tests/test_simulation.py``): at ``rtol = 1e-7, atol = (1e-9, 1e-6)`` (1e-9 rad on
    positions, 1e-6 rad/s on velocities) the tracking RMSE of every joint differs from a tenfold
    tighter run by well under 1 %, at about the cost of one step per 1 ms control period away
    from the vertical pose for a controller that restarts there. The other arguments are
    :class:`ErrorControlledIntegrator`'s.

    Args:
        restart: ``"at_jumps"`` (default): a restart only where the closed loop jumps, the dense
            output elsewhere; ``"each_instant"``: a fresh start at every control instant, the step
            ending there (module docstring).
    """

    name = "dp45"
    error_exponent = DP45_EXPONENT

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
        restart: str = "at_jumps",
    ):
        super().__init__(
            rtol, atol, first_step, min_step, max_step, safety, min_factor, max_factor, max_rejections
        )
        if restart not in RESTARTS:
            raise ConfigurationError(
                f"DormandPrince45 restart must be one of {list(RESTARTS)}, got {restart!r}: "
                '"each_instant" restarts at every control instant, "at_jumps" only where the '
                "closed loop jumps."
            )
        self.restart = restart
        self.reset()

    def kernel_spec(self) -> DormandPrinceSpec:
        """What the kernel's ``integrators.hpp`` runs (:mod:`nnsmc_pin.boundary`)."""
        return DormandPrinceSpec(
            control=self.error_control_spec(), restart=DormandPrinceRestart(self.restart)
        )

    def __repr__(self) -> str:
        return (
            f"DormandPrince45(rtol={self.rtol}, atol={self.atol}, min_step={self.min_step}, "
            f"max_step={self.max_step}, restart={self.restart!r})"
        )

    def reset(self) -> None:
        """Forget the carried step size and state, and zero :attr:`stats`."""
        self.stats = IntegrationStats()
        self._h = self.first_step
        self._stages: Vector | None = None
        self._t = 0.0
        """The time [s] the carried state ``_y`` is at (at or after the last control instant)."""
        self._y: Vector | None = None
        self._dense: Vector | None = None
        """The dense output of the last accepted step, once that step has crossed an instant."""
        self._dense_start, self._dense_step = 0.0, 0.0

    def restarts(self, jump: bool) -> bool:
        """Whether to restart at a control instant where the closed loop jumps (``jump``) or not."""
        return jump or self.restart == "each_instant"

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
        """Integrate from ``t`` to ``t_end`` [s] with as many accepted steps as the tolerance needs.

        Args:
            accel: Joint acceleration, continuous in ``(t, q, v)`` on ``[t, stop_at]``.
            t: Start time [s].
            t_end: End time [s], > ``t``.
            q: Joint positions at ``t`` [rad]. Shape (nv,).
            v: Joint velocities at ``t`` [rad/s]. Shape (nv,).
            a: ``accel(t, q, v)`` [rad/s^2], or None when not restarting. Shape (nv,).
            payload: The plant's payload mass (unused by this explicit method).
            restart: Start from ``(q, v, a)`` at ``t``. Otherwise carry on from the state and the
                last stage that the previous call left, at or after ``t`` (``q``, ``v`` and ``a``
                are then not read): ``accel`` is continuous across ``t``.
            stop_at: The next time [s] where the closed loop may jump, >= ``t_end``: a step ends
                exactly there and none crosses it. ``t_end`` when None. A state at ``t_end``
                that no step ends at is the dense output's.

        Returns:
            New arrays ``(q, v)`` at ``t_end``.

        Raises:
            SimulationDivergedError: The step fell below ``min_step`` or was rejected
                ``max_rejections`` times in a row.
        """
        n = q.shape[0]
        stop = t_end if stop_at is None else stop_at
        stages = self._stages
        if restart or stages is None or self._y is None:
            if a is None:
                raise StateError("DormandPrince45.advance restarts here: pass a = accel(t, q, v).")
            if stages is None or stages.shape[1] != 2 * n:
                stages = self._stages = np.empty((7, 2 * n))
            y = np.concatenate((q, v))
            stages[0, :n] = v
            stages[0, n:] = a
            self.stats.restarts += 1
        else:
            t, y = self._t, self._y
        h = self._first_step(t, stop)
        rate = joint_rate(accel, n)
        rejections = 0
        while t < t_end:
            wanted = h
            h, last = self._fit(h, stop - t)
            y_i = dp45_stages(rate, t, y, h, stages)
            self.stats.evaluations += 6
            norm, ratio = self._scaled_error(dp45_error(h, stages), y, y_i)
            if norm <= 1.0:  # NaN is rejected
                h_next = self._accepted(h, wanted, norm, rejections)
                t_new = stop if last else t + h
                if t_new > t_end:  # the step crosses the instant
                    self._dense = dp45_dense_output(y, y_i, stages, h)
                    self._dense_start, self._dense_step = t, h
                t, y = t_new, y_i
                stages[0] = stages[6]
                h, rejections = h_next, 0
                continue
            rejections += 1
            tried, h = h, self._rejected(h, norm)
            if self._gives_up(h, rejections):
                raise self.divergence_error(t, tried, h, norm, rejections, y, ratio, stages)
        self._h, self._t, self._y = h, t, y
        if t > t_end:
            assert self._dense is not None  # set by the step that crossed t_end
            y = dp45_interpolate(self._dense, (t_end - self._dense_start) / self._dense_step)
        return y[:n].copy(), y[n:].copy()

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
