"""Super-twisting sliding mode control on the computed-torque structure of eq. (14).

The super-twisting algorithm (Levant 1993, "Sliding order and sliding accuracy in sliding mode
control", International Journal of Control 58(6), 1247-1263) is a second-order sliding mode law:
its torque is continuous, ``-k1 |s|^(1/2) sign(s) + z``, and only the derivative of its integral
part, ``z' = -k2 sign(s)``, switches. It keeps ``s`` and ``s'`` at zero against a matched
perturbation whose *derivative* is bounded, where eq. (14)'s ``alpha tanh(s)`` only smooths the
first-order switching and leaves a boundary layer. Moreno and Osorio (2012), "Strict Lyapunov
functions for the super-twisting algorithm", IEEE Transactions on Automatic Control 57(4),
1035-1040, give the Lyapunov proof and the family of sufficient gain conditions; they also treat
the generalized law with linear terms, which is what we keep here (see
:class:`SuperTwistingController`).

Gains. On the computed-torque structure joint ``i`` sees ``M_ii s_i' ~ u_i + d_i`` with ``u`` the
robust part of the torque and ``d`` the perturbation torque (payload, friction, model error). With
``w = z + d`` the loop is the super-twisting system with gains ``k1 / M_ii`` and ``k2 / M_ii`` and
perturbation derivative ``d' / M_ii``. If ``|d_i'| <= L_i`` [N m/s], the classical sufficient
condition (Levant 1998, "Robust exact differentiation via sliding mode technique", Automatica
34(3), 379-384; the Lyapunov conditions of Moreno and Osorio 2012 have the same form, ``k2 > L``
and ``k1`` of the order of ``sqrt(M L)``) reads::

    k2_i > L_i,    k1_i^2 >= 4 M_ii L_i (k2_i + L_i) / (k2_i - L_i)

Our defaults assume ``L = 20 N m/s``: the paper's 2 kg payload at the arm's 0.7 m reach (l2 + l3)
changes its gravity torque at up to ``m g l q'`` = 14 N m/s per rad/s of joint speed, the paper's
trajectories stay near 1 rad/s, and the nominal model's friction error adds a few N m/s. So ``k2 =
1.1 L = 22 N m/s`` (Levant's margin above ``L``) and ``k1 = 5 N m/(rad/s)^(1/2)``. That ``k1`` meets
the second inequality only for ``M_ii`` below 0.015 kg m^2, not for the paper robot (``M_33 = 0.2``,
``M_22`` up to 3.7 kg m^2, which would need ``k1`` of 18 to 80): near ``s = 0`` the law's gain ``k1
/ (2 |s|^(1/2))`` is unbounded, and the sampled loop keeps ``s`` only within ``O(dt^2)`` of zero,
with a constant that grows with the gains (Levant 1993), and so large a ``k1`` makes the 1 kHz loop
chatter. The linear term ``K s`` of eq. (14) does the reaching far from the surface instead, so
``k1`` need not, and ``z`` takes the slow part of the perturbation. A payload *step* has an
unbounded derivative and is outside every such condition: ``z`` then integrates at ``k2`` until it
has absorbed the step, which the logged ``z`` shows. The tuner's result on the held-out scenario is
in docs/paper/results.md ("Super-twisting SMC"); it is reported, not made the default, as for the NNSMC's
learning rates.

Discretization: one Euler step per control period, ``z_{k+1} = z_k - dt k2 sign(s_k)``, the
explicit adapted state of :meth:`SuperTwistingController.update`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import Controller, gain_vector
from nnsmc_pin.controllers.computed_torque import ComputedTorque, require_vector_space
from nnsmc_pin.controllers.sliding_surface import slope_surface
from nnsmc_pin.controllers.table2 import TABLE2_ROBUST_GAIN, TABLE2_SLOPE, table2_gain
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.trajectory import ReferenceSample

Vector = NDArray[np.float64]

PERTURBATION_RATE_BOUND = 20.0
"""The assumed bound ``L`` of the perturbation torque's derivative [N m/s], see the module docstring."""
DEFAULT_K2 = 1.1 * PERTURBATION_RATE_BOUND
"""Default k2 [N m/s]: Levant's ``k2 = 1.1 L``, above ``L`` as the sufficient condition asks."""
DEFAULT_K1 = 5.0
"""Default k1 [N m/(rad/s)^(1/2)]: 5 N m at ``|s| = 1 rad/s``, 0.5 N m at 0.01 rad/s (our choice,
below the sufficient condition for the paper robot's inertias, see the module docstring)."""


@dataclass(frozen=True)
class SuperTwistingSpec:
    """The kernel record of the super-twisting SMC (``super_twisting.hpp``).

    ``integral_term`` is ``z`` at the start of the run, ``dt`` its step; the gains as the
    controller's attributes of the same names, each shape (nv,).
    """

    slope: Vector
    robust_gain: Vector
    k1: Vector
    k2: Vector
    integral_term: Vector
    dt: float


@dataclass(frozen=True)
class SuperTwistingState:
    """The adapted state after a kernel run: the integral ``z`` [N m]. Shape (nv,)."""

    integral_term: Vector


class SuperTwistingController(Controller):
    """Super-twisting SMC: ``tau = C^ q_s' + G^ + M^ q_s'' - k1 |s|^(1/2) sign(s) + z - K s``.

    Eq. (14) of the paper with its switching term ``-alpha tanh(s)`` replaced by the super-twisting
    term ``-k1 |s|^(1/2) sign(s) + z``, ``z' = -k2 sign(s)``: the same sliding surface
    ``s = e' + lambda e`` (eq. 8), the same reference state ``q_s' = q_d' - lambda e``,
    ``q_s'' = q_d'' - lambda e'`` (eq. 13) and the same nominal model terms. We keep eq. (14)'s
    linear term ``-K s``, with Table 2's ``K``: the issue asks for eq. (14)'s computed-torque
    structure, the linear term is the "generalized" super-twisting of Moreno and Osorio (2012),
    whose Lyapunov proof it keeps, and it gives the exponential reaching far from the surface where
    ``|s|^(1/2)`` is weak, so the comparison with SMC differs only in the switching term.
    ``robust_gain=0`` gives Levant's plain law.

    The integral ``z`` [N m] is explicit adapted state: :meth:`torque` reads it, :meth:`update`
    advances it by one control period, :meth:`adapted_gains` logs it as ``"z"``.

    Args:
        robot: Nominal model, eq. (2).
        dt: Control period [s], the step of ``z``.
        slope: lambda [1/s], > 0. Shape () or (nv,). Default Table 2.
        robust_gain: K [N m s/rad], >= 0. Shape () or (nv,). Default Table 2.
        k1: Gain of ``|s|^(1/2) sign(s)`` [N m/(rad/s)^(1/2)], > 0. Shape () or (nv,).
            Default :data:`DEFAULT_K1`.
        k2: Rate of ``z``, ``|z'| = k2`` [N m/s], > 0. Shape () or (nv,). Default
            :data:`DEFAULT_K2`.
        integral_term: Initial ``z`` [N m], finite, any sign; :meth:`reset` returns to it.
            Shape () or (nv,). Default 0.
    """

    name = "super_twisting"
    torque_jumps = True  # the integral z steps by dt z' at each control instant
    gain_bounds = {"slope": "> 0", "robust_gain": ">= 0", "k1": "> 0", "k2": "> 0"}

    def __init__(
        self,
        robot: RobotModel,
        dt: float,
        slope: ArrayLike | None = None,
        robust_gain: ArrayLike | None = None,
        k1: ArrayLike = DEFAULT_K1,
        k2: ArrayLike = DEFAULT_K2,
        integral_term: ArrayLike = 0.0,
    ):
        super().__init__(robot, dt)
        require_vector_space(robot)
        n = robot.nv
        self.slope = gain_vector(table2_gain(slope, TABLE2_SLOPE, "slope", n), "slope", n)
        self.robust_gain = gain_vector(
            table2_gain(robust_gain, TABLE2_ROBUST_GAIN, "robust_gain", n),
            "robust_gain",
            n,
            allow_zero=True,
        )
        self.k1 = gain_vector(k1, "k1", n)
        self.k2 = gain_vector(k2, "k2", n)
        self.initial_integral_term = _torque_vector(integral_term, "integral_term", n)
        self.integral_term = self.initial_integral_term.copy()
        self._dynamics = ComputedTorque(robot)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(slope={self.slope.tolist()}, "
            f"robust_gain={self.robust_gain.tolist()}, k1={self.k1.tolist()}, "
            f"k2={self.k2.tolist()}, integral_term={self.integral_term.tolist()}, dt={self.dt})"
        )

    def reset(self) -> None:
        """Restore the initial integral ``z``."""
        self.integral_term = self.initial_integral_term.copy()

    def sliding_surface(self, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """``s = e' + lambda e`` [rad/s], eq. (8). Shape (nv,)."""
        return slope_surface(self.slope, q, v, ref)[0]

    def torque(self, t: float, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """Super-twisting torque [N m] with the current ``z``. Shape (nv,)."""
        s, edot = slope_surface(self.slope, q, v, ref)
        # v - q_s' = s and q_s'' = q_d'' - lambda e', eq. (13), as in eq. (14).
        tau = self._dynamics.with_difference(q, v, s, ref.a - self.slope * edot)
        tau -= self.k1 * np.sqrt(np.abs(s)) * np.sign(s)
        tau += self.integral_term
        tau -= self.robust_gain * s
        return tau

    def integral_rate(self, s: Vector) -> Vector:
        """``z' = -k2 sign(s)`` [N m/s] for surface value ``s`` [rad/s]. Shape (nv,)."""
        return -(self.k2 * np.sign(s))

    def update(self, t: float, q: Vector, v: Vector, ref: ReferenceSample, tau: Vector) -> None:
        """``z <- z + dt z'``: one Euler step of ``z' = -k2 sign(s)``."""
        s = self.sliding_surface(q, v, ref)
        self.integral_term = self.integral_term + self.dt * self.integral_rate(s)

    def adapted_gains(self) -> dict[str, Vector]:
        """``z``: the integral term [N m]. Shape (nv,)."""
        return {"z": self.integral_term.copy()}

    def kernel_spec(self) -> SuperTwistingSpec:
        """What the kernel's ``super_twisting.hpp`` runs (:mod:`nnsmc_pin.boundary`)."""
        return SuperTwistingSpec(
            slope=self.slope,
            robust_gain=self.robust_gain,
            k1=self.k1,
            k2=self.k2,
            integral_term=self.integral_term,
            dt=self.dt,
        )

    def restore_state(self, state: SuperTwistingState) -> None:
        """Take the adapted state a kernel run ended with, as after a Python run."""
        self.integral_term = np.array(state.integral_term, dtype=float)


def _torque_vector(value: ArrayLike, name: str, n: int) -> Vector:
    """A torque per joint [N m] of any sign: a number or ``n`` finite numbers. Shape (n,).

    Raises:
        ConfigurationError: Not numeric, a boolean, the wrong shape, or not finite.
    """
    array = np.asarray(value) if not isinstance(value, str) else None
    if array is None or array.dtype.kind not in "iuf":
        raise ConfigurationError(f"{name} must be a number or {n} numbers [N m], got {value!r}.")
    array = np.broadcast_to(array, (n,)).astype(float) if array.ndim == 0 else array.astype(float)
    if array.shape != (n,):
        raise ConfigurationError(
            f"{name} must be a number or a list of {n} numbers (one per joint), got shape "
            f"{array.shape}: {array}."
        )
    if not np.all(np.isfinite(array)):
        raise ConfigurationError(f"{name} must be finite, got {array}.")
    return array
