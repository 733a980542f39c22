"""The Dormand-Prince 5(4) integrator with first-same-as-last and error-per-step control.

The method of MATLAB's ``ode45`` and Simulink's default variable-step solver, on the stages of
:func:`~.runge_kutta.dp45_stages` and the step-size rules of
:class:`~.integrators.ErrorControlledIntegrator`; the kernel's twin is ``integrators.hpp``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import SimulationDivergedError
from nnsmc_pin.plant.integrators import ErrorControlledIntegrator, IntegrationStats, IntegratorSpec
from nnsmc_pin.plant.runge_kutta import DP45_C, DP45_E, Acceleration, dp45_stages

Vector = NDArray[np.float64]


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
