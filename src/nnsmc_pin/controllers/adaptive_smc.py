"""Sliding mode control with an adaptive switching gain: eq. (14) with ``alpha`` adapted online.

The switching gain follows the adaptive law of Huang, Kuo and Chang (2008), "Adaptive sliding-mode
control for nonlinear systems with uncertain parameters", IEEE Transactions on Systems, Man, and
Cybernetics, Part B 38(2), 534-539: ``alpha_i' = gamma_i |s_i|``, which needs no bound of the
uncertainty. Pure integration of ``|s|`` grows without bound once a boundary layer (``tanh``) or
noise keeps ``s`` from reaching zero, so we add the remedy of Plestan, Shtessel, Bregeault and
Poznyak (2010), "New methodologies for adaptive sliding mode control", International Journal of
Control 83(9), 1907-1919: a band ``|s_i| <= epsilon_i`` inside which the gain does not grow
(``decrease=False``, a dead zone) or decreases, ``alpha_i' = gamma_i |s_i| sign(|s_i| - epsilon_i)``
(``decrease=True``, their law). Both are projected onto ``[alpha_min, alpha_max]``, so the gain is
bounded whatever the signals.

Discretization: one Euler step per control period, ``alpha_{k+1} = P(alpha_k + dt alpha'_k)``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import Controller, gain_vector, libm_tanh
from nnsmc_pin.controllers.computed_torque import ComputedTorque, require_vector_space
from nnsmc_pin.controllers.sliding_surface import slope_surface
from nnsmc_pin.controllers.smc import sliding_mode_gains
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.trajectory import ReferenceSample

Vector = NDArray[np.float64]

DEFAULT_ADAPTATION_RATE = 200.0
"""Default gamma [N m / rad]: ``|s| = 0.1 rad/s`` raises alpha by 20 N m/s (our choice)."""
DEFAULT_DEAD_ZONE = 0.02
"""Default epsilon [rad/s]: about ``lambda`` times two encoder counts for lambda = 10 1/s."""


@dataclass(frozen=True)
class AdaptiveSMCSpec:
    """The kernel record of the adaptive SMC (``adaptive_smc.hpp``).

    ``switching_gain`` is the gain at the start of the run, the other fields the controller's attributes
    of the same names.
    """

    slope: Vector
    robust_gain: Vector
    switching_gain: Vector
    adaptation_rate: Vector
    dead_zone: Vector
    boundary_layer: Vector
    min_switching_gain: Vector
    max_switching_gain: Vector
    decrease: bool
    dt: float


@dataclass(frozen=True)
class AdaptiveSMCState:
    """The adapted state after a kernel run: the switching gain alpha [N m]. Shape (nv,)."""

    switching_gain: Vector


class AdaptiveSlidingModeController(Controller):
    """Adaptive-gain SMC: ``tau = C^ q_s' + G^ + M^ q_s'' - alpha tanh(s / phi) - K s``.

    Eq. (14) of the paper with a boundary layer ``phi`` and the switching gain ``alpha`` adapted by
    Huang et al. (2008) with the band of Plestan et al. (2010), see the module docstring.

    Args:
        robot: Nominal model, eq. (2).
        dt: Control period [s], the adaptation step.
        slope: lambda [1/s], > 0. Shape () or (nv,). Default Table 2.
        robust_gain: K [N m s/rad], > 0. Shape () or (nv,). Default Table 2.
        switching_gain: Initial alpha [N m], >= 0. Shape () or (nv,). Default Table 2.
        adaptation_rate: gamma [N m/rad], >= 0. Shape () or (nv,). Default 200.
        dead_zone: epsilon [rad/s], >= 0: no growth while ``|s_i| <= epsilon_i``. Default
            0.02 rad/s.
        decrease: Inside the band, decrease alpha at ``gamma |s|`` (Plestan et al.) instead of
            holding it. Default False.
        boundary_layer: phi [rad/s], > 0. Default 1 rad/s, eq. (14)'s ``tanh(s)``.
        min_switching_gain: alpha_min [N m], >= 0. Default 0.
        max_switching_gain: alpha_max [N m], >= alpha_min and >= the initial alpha. Default
            ``K phi``: in the boundary layer alpha then adds at most ``K`` to the linear gain, so
            the sampled loop's gain at most doubles (it is the stiff ``K dt / M_11`` that limits
            the sampling rate, see :mod:`nnsmc_pin.simulation.simulator`).
    """

    name = "asmc"
    torque_jumps = True  # the switching gain steps at each control instant
    gain_bounds = {
        "slope": "> 0",
        "robust_gain": "> 0",
        "switching_gain": ">= 0",
        "adaptation_rate": ">= 0",
        "dead_zone": ">= 0",
        "boundary_layer": "> 0",
    }

    def __init__(
        self,
        robot: RobotModel,
        dt: float,
        slope: ArrayLike | None = None,
        robust_gain: ArrayLike | None = None,
        switching_gain: ArrayLike | None = None,
        adaptation_rate: ArrayLike = DEFAULT_ADAPTATION_RATE,
        dead_zone: ArrayLike = DEFAULT_DEAD_ZONE,
        decrease: bool = False,
        boundary_layer: ArrayLike = 1.0,
        min_switching_gain: ArrayLike = 0.0,
        max_switching_gain: ArrayLike | None = None,
    ):
        super().__init__(robot, dt)
        require_vector_space(robot)
        n = robot.nv
        self.slope, self.robust_gain, initial = sliding_mode_gains(n, slope, robust_gain, switching_gain)
        self.adaptation_rate = gain_vector(adaptation_rate, "adaptation_rate", n, allow_zero=True)
        self.dead_zone = gain_vector(dead_zone, "dead_zone", n, allow_zero=True)
        self.decrease = bool(decrease)
        self.boundary_layer = gain_vector(boundary_layer, "boundary_layer", n)
        self.min_switching_gain = gain_vector(
            min_switching_gain, "min_switching_gain", n, allow_zero=True
        )
        self.max_switching_gain = gain_vector(
            self.robust_gain * self.boundary_layer if max_switching_gain is None else max_switching_gain,
            "max_switching_gain",
            n,
            allow_zero=True,
        )
        if np.any(self.max_switching_gain < self.min_switching_gain) or np.any(
            (initial < self.min_switching_gain) | (initial > self.max_switching_gain)
        ):
            raise ConfigurationError(
                f"Need min_switching_gain <= switching_gain <= max_switching_gain, got "
                f"{self.min_switching_gain} <= {initial} <= {self.max_switching_gain}. Widen the "
                "bounds or change the initial gain."
            )
        self.initial_switching_gain = initial
        self.switching_gain = initial.copy()
        self._dynamics = ComputedTorque(robot)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(slope={self.slope.tolist()}, "
            f"robust_gain={self.robust_gain.tolist()}, "
            f"switching_gain={self.switching_gain.tolist()}, "
            f"adaptation_rate={self.adaptation_rate.tolist()}, dead_zone={self.dead_zone.tolist()}, "
            f"decrease={self.decrease}, boundary_layer={self.boundary_layer.tolist()}, "
            f"bounds=[{self.min_switching_gain.tolist()}, {self.max_switching_gain.tolist()}], "
            f"dt={self.dt})"
        )

    def reset(self) -> None:
        """Restore the initial switching gain."""
        self.switching_gain = self.initial_switching_gain.copy()

    def sliding_surface(self, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """``s = e' + lambda e`` [rad/s], eq. (8). Shape (nv,)."""
        return slope_surface(self.slope, q, v, ref)[0]

    def torque(self, t: float, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """Eq. (14) with the current switching gain [N m]. Shape (nv,)."""
        s, edot = slope_surface(self.slope, q, v, ref)
        tau = self._dynamics.with_difference(q, v, s, ref.a - self.slope * edot)
        tau -= self.switching_gain * libm_tanh(s / self.boundary_layer)
        tau -= self.robust_gain * s
        return tau

    def gain_rate(self, s: Vector) -> Vector:
        """``alpha'`` [N m/s] before projection, for surface value ``s`` [rad/s]. Shape (nv,)."""
        magnitude = np.abs(s)
        outside = magnitude > self.dead_zone
        if self.decrease:
            return self.adaptation_rate * magnitude * np.where(outside, 1.0, -1.0)
        return self.adaptation_rate * magnitude * outside

    def update(self, t: float, q: Vector, v: Vector, ref: ReferenceSample, tau: Vector) -> None:
        """``alpha <- P(alpha + dt alpha')``, projected onto ``[alpha_min, alpha_max]``."""
        rate = self.gain_rate(self.sliding_surface(q, v, ref))
        self.switching_gain = np.clip(
            self.switching_gain + self.dt * rate, self.min_switching_gain, self.max_switching_gain
        )

    def adapted_gains(self) -> dict[str, Vector]:
        """``alpha``: the switching gain [N m]. Shape (nv,)."""
        return {"alpha": self.switching_gain.copy()}

    def kernel_spec(self) -> AdaptiveSMCSpec:
        """What the kernel's ``adaptive_smc.hpp`` runs (:mod:`nnsmc_pin.boundary`)."""
        return AdaptiveSMCSpec(**{f.name: getattr(self, f.name) for f in fields(AdaptiveSMCSpec)})

    def restore_state(self, state: AdaptiveSMCState) -> None:
        """Take the adapted state a kernel run ended with, as after a Python run."""
        self.switching_gain = np.array(state.switching_gain, dtype=float)
