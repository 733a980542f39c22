"""Conventional sliding mode control on the nominal model, eq. (8)-(14), Table 2 gains."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import Controller, gain_vector, libm_tanh
from nnsmc_pin.controllers.computed_torque import ComputedTorque, require_vector_space
from nnsmc_pin.controllers.sliding_surface import slope_surface
from nnsmc_pin.controllers.table2 import (
    TABLE2_ROBUST_GAIN,
    TABLE2_SLOPE,
    TABLE2_SWITCHING_GAIN,
    table2_gain,
)
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.trajectory import ReferenceSample

Vector = NDArray[np.float64]


def sliding_mode_gains(
    n: int,
    slope: ArrayLike | None,
    robust_gain: ArrayLike | None,
    switching_gain: ArrayLike | None,
) -> tuple[Vector, Vector, Vector]:
    """Validated ``(lambda, K, alpha)`` of eq. (14), Table 2's where None. Each shape (n,).

    Raises:
        ConfigurationError: A gain of the wrong shape, not finite, or not positive (alpha >= 0).
    """
    return (
        gain_vector(table2_gain(slope, TABLE2_SLOPE, "slope", n), "slope", n),
        gain_vector(table2_gain(robust_gain, TABLE2_ROBUST_GAIN, "robust_gain", n), "robust_gain", n),
        gain_vector(
            table2_gain(switching_gain, TABLE2_SWITCHING_GAIN, "switching_gain", n),
            "switching_gain",
            n,
            allow_zero=True,
        ),
    )


@dataclass(frozen=True)
class SMCSpec:
    """The kernel record of SMC (``smc.hpp``): lambda [1/s], K [N m s/rad], alpha [N m], (nv,)."""

    slope: Vector
    robust_gain: Vector
    switching_gain: Vector


class SlidingModeController(Controller):
    """SMC, eq. (14): ``tau = C^ q_s' + G^ + M^ q_s'' - alpha tanh(s) - K s``.

    With ``e = q - q_d`` (eq. 7), the sliding surface ``s = e' + lambda e`` (eq. 8, n = 2) and the
    reference state ``q_s' = q_d' - lambda e``, ``q_s'' = q_d'' - lambda e'`` (eq. 13). The hatted
    terms come from the nominal model, which knows neither payload nor friction.

    Args:
        robot: Nominal model, eq. (2).
        dt: Control period [s] (the law is static; dt is only validated and kept).
        slope: lambda [1/s], > 0. Shape () or (nv,). Default Table 2.
        robust_gain: K [N m s/rad], > 0. Shape () or (nv,). Default Table 2.
        switching_gain: alpha [N m], >= 0. Shape () or (nv,). Default Table 2.
    """

    name = "smc"
    torque_jumps = False  # no state: the torque is continuous across the instants
    gain_bounds = {"slope": "> 0", "robust_gain": "> 0", "switching_gain": ">= 0"}

    def __init__(
        self,
        robot: RobotModel,
        dt: float,
        slope: ArrayLike | None = None,
        robust_gain: ArrayLike | None = None,
        switching_gain: ArrayLike | None = None,
    ):
        super().__init__(robot, dt)
        require_vector_space(robot)
        self.slope, self.robust_gain, self.switching_gain = sliding_mode_gains(
            robot.nv, slope, robust_gain, switching_gain
        )
        self._dynamics = ComputedTorque(robot)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(slope={self.slope.tolist()}, "
            f"robust_gain={self.robust_gain.tolist()}, "
            f"switching_gain={self.switching_gain.tolist()}, dt={self.dt})"
        )

    def sliding_surface(self, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """``s = e' + lambda e`` [rad/s], eq. (8). Shape (nv,)."""
        return slope_surface(self.slope, q, v, ref)[0]

    def torque(self, t: float, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """SMC torque [N m], eq. (14). Shape (nv,)."""
        s, edot = slope_surface(self.slope, q, v, ref)
        # v - q_s' = s, so the model term needs only s and q_s''.
        tau = self._dynamics.with_difference(q, v, s, ref.a - self.slope * edot)
        tau -= self.switching_gain * libm_tanh(s)
        tau -= self.robust_gain * s
        return tau

    def kernel_spec(self) -> SMCSpec:
        """What the kernel's ``smc.hpp`` runs (:mod:`nnsmc_pin.boundary`)."""
        return SMCSpec(
            slope=self.slope, robust_gain=self.robust_gain, switching_gain=self.switching_gain
        )
