"""A linearly implicit, stiff-aware integrator: the second-order Rosenbrock-W method ROS2.

Verwer, Spee, Blom and Hundsdorfer (1999), "A second-order Rosenbrock method applied to
photochemical dispersion problems", SIAM Journal on Scientific Computing 20(4), 1456-1480. For
``y' = f(t, y)`` with ``y = (q, qdot)``, ``gamma = 1 + 1/sqrt(2)`` and ``W = I - gamma h J``::

    W k1 = f(t, y)
    W k2 = f(t + h, y + h k1) - 2 k1
    y_new = y + 3/2 h k1 + 1/2 h k2,       error estimate  y_new - (y + h k1) = h/2 (k1 + k2).

It is L-stable and of order two for *any* matrix ``J`` (a W-method), so the Jacobian may be
approximate and old: it is formed by forward differences of the closed loop (``2 nv``
evaluations) and refreshed every ``jacobian_every`` control periods, after a rejected step, and
when the payload mass changes. A step costs two evaluations, the first of which the simulator
already has, so away from rejections a control period costs ``1 + 2 nv / jacobian_every``
evaluations beyond the one at its start. Near the vertical pose of paper-sim, where the closed
loop's pole ``-K_1 / M_11`` reaches ``-2.3e4 1/s``, Dormand-Prince needs steps of 3e-6 to 1e-4 s;
ROS2 is not limited by that pole.

Coulomb friction. ``f2 sign(qdot)`` has no derivative at a velocity reversal, and a difference
quotient across one is of order ``f2 / (M delta)``: an enormous, meaningless Jacobian entry. The
Jacobian is therefore taken with the friction's sign held at its value at the base state (a
documented regularization of ``J`` only: every stage evaluates the true plant, sign included),
so the discontinuity is stepped over by the error control, as Dormand-Prince does. Scipy's
implicit Radau and BDF, which iterate to convergence, stall at such a reversal instead (measured
on paper-sim: at t = 10.0000173 s).

Step-size control is that of :class:`~nnsmc_pin.plant.dormand_prince.DormandPrince45` with the
exponent of a first-order error estimate, ``h_new = h min(max_factor, max(min_factor, safety
norm^(-1/2)))``, and the step never crosses a control instant. The default tolerances,
``rtol = 1e-4`` and ``atol = (1e-6 rad, 1e-3 rad/s)``, let paper-sim take one step per 1 ms control
period throughout (the estimate is of the first-order solution, so it is pessimistic); the
benchmark and docs/guides/engines.md compare the result with Dormand-Prince's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import SimulationDivergedError, StateError
from nnsmc_pin.plant.integrators import (
    ErrorControlledIntegrator,
    ErrorControlSpec,
    IntegrationStats,
    Vector,
)
from nnsmc_pin.plant.runge_kutta import Acceleration
from nnsmc_pin.validation import check_scalar

ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)
"""gamma of ROS2: the value that makes it L-stable."""


def lu_factor(A: Vector) -> tuple[Vector, NDArray[np.intp]]:
    """Gaussian elimination with partial pivoting of a small square matrix: ``P A = L U``.

    Written out, not LAPACK's, so that the kernel's ``rosenbrock.hpp`` performs the same
    floating-point operations in the same order: both engines then solve bit for bit alike.

    Returns:
        ``(LU, pivots)``: ``U`` on and above the diagonal, the multipliers of ``L`` below it, and
        the row swapped with row ``k`` at step ``k``.
    """
    lu = np.array(A, dtype=float)
    size = lu.shape[0]
    pivots = np.empty(size, dtype=np.intp)
    for k in range(size):
        p = k + int(np.argmax(np.abs(lu[k:, k])))
        pivots[k] = p
        if p != k:
            lu[[k, p]] = lu[[p, k]]
        lu[k + 1 :, k] /= lu[k, k]
        lu[k + 1 :, k + 1 :] -= np.outer(lu[k + 1 :, k], lu[k, k + 1 :])
    return lu, pivots


def lu_solve(factors: tuple[Vector, NDArray[np.intp]], b: Vector) -> Vector:
    """``x`` with ``A x = b`` from :func:`lu_factor`'s factors, column by column."""
    lu, pivots = factors
    x = np.array(b, dtype=float)
    size = x.shape[0]
    for k in range(size):  # x <- P b: the row swaps in the order they were made
        p = pivots[k]
        if p != k:
            x[k], x[p] = x[p], x[k]
    for k in range(size):  # L y = P b, L unit lower triangular
        x[k + 1 :] -= lu[k + 1 :, k] * x[k]
    for k in range(size - 1, -1, -1):  # U x = y
        x[k] /= lu[k, k]
        x[:k] -= lu[:k, k] * x[k]
    return x


@dataclass(frozen=True)
class Rosenbrock2Spec:
    """The kernel record of :class:`Rosenbrock2` (``integrators_spec.hpp``).

    Its step-size control, and the control periods between two Jacobian refreshes.
    """

    control: ErrorControlSpec
    jacobian_every: int


class Rosenbrock2(ErrorControlledIntegrator):
    """ROS2 with error control and a finite-difference Jacobian; see the module docstring.

    The arguments ``rtol``, ``atol``, ``first_step``, ``min_step``, ``max_step``, ``safety``,
    ``min_factor``, ``max_factor`` and ``max_rejections`` are those of
    :class:`ErrorControlledIntegrator`.

    Args:
        jacobian_every: Control periods between two Jacobian refreshes, >= 1.
    """

    name = "ros2"
    error_exponent = -0.5

    def __init__(
        self,
        rtol: float = 1e-4,
        atol: float | tuple[float, float] = (1e-6, 1e-3),
        *,
        jacobian_every: int = 10,
        first_step: float | None = None,
        min_step: float = 1e-9,
        max_step: float = math.inf,
        safety: float = 0.9,
        min_factor: float = 0.2,
        max_factor: float = 5.0,
        max_rejections: int = 50,
    ):
        super().__init__(
            rtol, atol, first_step, min_step, max_step, safety, min_factor, max_factor, max_rejections
        )
        self.jacobian_every = check_scalar(
            jacobian_every, "Rosenbrock2 jacobian_every", integer=True, minimum=1
        )
        self.reset()

    def kernel_spec(self) -> Rosenbrock2Spec:
        """What the kernel's ``rosenbrock.hpp`` runs (:mod:`nnsmc_pin.boundary`)."""
        return Rosenbrock2Spec(control=self.error_control_spec(), jacobian_every=self.jacobian_every)

    def __repr__(self) -> str:
        return (
            f"Rosenbrock2(rtol={self.rtol}, atol={self.atol}, jacobian_every={self.jacobian_every}, "
            f"min_step={self.min_step}, max_step={self.max_step})"
        )

    def reset(self) -> None:
        """Forget the carried step size and the Jacobian; zero :attr:`stats`."""
        self.stats = IntegrationStats()
        self._h = self.first_step
        self._jacobian: Vector | None = None
        self._age = 0
        self._factor: tuple[float, tuple[Vector, NDArray[np.intp]]] | None = None
        self._payload: object = None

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
        """Integrate from ``t`` to ``t_end`` [s] given ``a = accel(t, q, v)``; return ``(q, v)``.

        Args:
            accel: Joint acceleration ``accel(t, q, v, sign=None)``; with ``sign`` the plant's
                Coulomb friction uses that sign instead of ``sign(v)`` (for the Jacobian).
            t: Start time [s].
            t_end: End time [s], > ``t``.
            q: Joint positions at ``t`` [rad]. Shape (nv,).
            v: Joint velocities at ``t`` [rad/s]. Shape (nv,).
            a: ``accel(t, q, v)`` [rad/s^2]. Shape (nv,).
            payload: The plant's payload mass; a change refreshes the Jacobian.
            restart: Not read: every call restarts (:meth:`restarts`).
            stop_at: Not read: every call ends a step at ``t_end``.

        Raises:
            SimulationDivergedError: The step fell below ``min_step`` or was rejected
                ``max_rejections`` times in a row.
        """
        if a is None:
            raise StateError("Rosenbrock2.advance restarts at every call: pass a = accel(t, q, v).")
        n = q.shape[0]
        y = np.concatenate((q, v))
        f0 = np.concatenate((v, a))
        self.stats.restarts += 1
        if self._jacobian is None or self._age >= self.jacobian_every or payload != self._payload:
            self._refresh(accel, t, q, v, a)
            self._payload = payload
        self._age += 1
        h = self._first_step(t, t_end)
        rejections = 0
        while True:
            wanted = h
            h, last = self._fit(h, t_end - t)
            factor = self._lu(h)
            k1 = lu_solve(factor, f0)
            y1 = y + h * k1
            a1 = accel(t + h, y1[:n], y1[n:])
            f1 = np.concatenate((y1[n:], a1))
            k2 = lu_solve(factor, f1 - 2.0 * k1)
            self.stats.evaluations += 1
            y_new = y + (1.5 * h) * k1 + (0.5 * h) * k2
            norm, ratio = self._scaled_error((0.5 * h) * (k1 + k2), y, y_new)
            if norm <= 1.0:  # NaN is rejected
                h_next = self._accepted(h, wanted, norm, rejections)
                t = t_end if last else t + h
                y = y_new
                h, rejections = h_next, 0
                if last:
                    self._h = h
                    return y[:n].copy(), y[n:].copy()
                a = accel(t, y[:n], y[n:])
                self.stats.evaluations += 1
                f0 = np.concatenate((y[n:], a))
                continue
            rejections += 1
            tried, h = h, self._rejected(h, norm)
            if self._gives_up(h, rejections):
                raise self.divergence_error(t, tried, h, norm, rejections, y, ratio)
            if rejections == 1:  # a fresh Jacobian before trying again
                self._refresh(accel, t, y[:n], y[n:], f0[n:])

    def _refresh(self, accel: Acceleration, t: float, q: Vector, v: Vector, a: Vector) -> None:
        self._jacobian = self.jacobian(accel, t, q, v, a)
        self._age = 0
        self._factor = None

    def jacobian(self, accel: Acceleration, t: float, q: Vector, v: Vector, a: Vector) -> Vector:
        """Forward-difference Jacobian of ``(q, v) -> (v, accel)`` at ``t``, friction sign held.

        Args:
            accel: Joint acceleration ``accel(t, q, v, sign=None)``.
            t: Time [s].
            q: Joint positions [rad]. Shape (nv,).
            v: Joint velocities [rad/s]. Shape (nv,).
            a: ``accel(t, q, v)`` [rad/s^2]. Shape (nv,).

        Returns:
            ``[[0, I], [da/dq, da/dv]]``. Shape (2 nv, 2 nv). Counts ``2 nv`` evaluations.
        """
        n = q.shape[0]
        sign = np.sign(v)
        jacobian = np.zeros((2 * n, 2 * n))
        jacobian[:n, n:] = np.eye(n)
        y = np.concatenate((q, v))
        for j in range(2 * n):
            delta = 1.4901161193847656e-08 * max(1.0, abs(y[j]))  # sqrt(eps) max(1, |y_j|)
            y_j = y.copy()
            y_j[j] += delta
            jacobian[n:, j] = (accel(t, y_j[:n], y_j[n:], sign) - a) / delta
        self.stats.evaluations += 2 * n
        return jacobian

    def _lu(self, h: float) -> tuple[Vector, NDArray[np.intp]]:
        """LU factors of ``W = I - gamma h' J``, kept while ``J`` and ``h`` (to 1e-9) do not change.

        Reusing the factors of an ``h'`` within 1e-9 of ``h`` is exact for a W-method: it is
        ``W = I - gamma h J'`` with ``J' = (h'/h) J``, another admissible matrix.
        """
        if self._factor is None or abs(h - self._factor[0]) > 1e-9 * self._factor[0]:
            assert self._jacobian is not None
            W = np.eye(self._jacobian.shape[0]) - (ROS2_GAMMA * h) * self._jacobian
            self._factor = (h, lu_factor(W))
        return self._factor[1]

    def divergence_error(
        self, t: float, tried: float, h: float, norm: float, rejections: int, y: Vector, ratio: Vector
    ) -> SimulationDivergedError:
        """The error to raise when the step-size control fails: where, in which joint, and why."""
        n = y.shape[0] // 2
        worst = int(np.argmax(np.where(np.isfinite(ratio), np.abs(ratio), np.inf)))
        joint, signal = worst % n, ("q" if worst < n else "qdot")
        why = self._why(h, rejections)
        return SimulationDivergedError(
            f"Simulation diverged at t = {t:.6g} s in joint {joint + 1}: the ROS2 error control "
            f"failed ({why}; scaled error {norm:.3g} after a step of {tried:.3g} s). State: "
            f"q = {y[:n]}, qdot = {y[n:]}. The closed loop is blowing up or is discontinuous in "
            "the state: lower the gains, or loosen rtol/atol.",
            time=t,
            joint=joint,
            signal=signal,
        )
