"""Slotine-Li adaptive computed torque with physically consistent parameter estimates.

Slotine, J.-J. E. and Li, W. (1987), "On the adaptive control of robot manipulators", The
International Journal of Robotics Research 6(3), 49-59. With ``e = q - q_d`` (eq. 7 of our paper),
``s = e' + Lambda e``, the reference velocity ``v_r = q_d' - Lambda e`` and acceleration
``a_r = q_d'' - Lambda e'``::

    tau = Y(q, v, v_r, a_r) theta^ - K_D s,        theta^' = -Gamma Y^T s,

where ``Y(q, v, v_r, a_r) theta = M(q) a_r + C(q, v) v_r + G(q)`` is linear in the dynamic
parameters ``theta`` (10 per body), ``C`` is the Christoffel-form Coriolis matrix (``M' - 2C`` skew,
which the Lyapunov proof needs) and ``Gamma`` the adaptation gain (Slotine and Li write it
``Gamma^-1``, the inverse of the weight of the parameter error in the Lyapunov function).

The regressor. Pinocchio's ``computeJointTorqueRegressor(q, x, a)`` gives ``Y_rnea`` with
``Y_rnea theta = rnea(q, x, a) = M a + C(q, x) x + G``: the velocity enters the Coriolis term twice.
``C(q, x) y`` is symmetric and bilinear in ``(x, y)``, so polarization gives
``C(q, v) v_r = 1/4 [C(q, v + v_r)(v + v_r) - C(q, v - v_r)(v - v_r)]`` and::

    Y(q, v, v_r, a_r) = Y_rnea(q, (v + v_r) / 2, a_r) - Y_rnea,0(q, (v - v_r) / 2, 0)

with ``Y_rnea,0`` the regressor of the model without gravity (the same identity as
:class:`~nnsmc_pin.controllers.computed_torque.ComputedTorque`). Since ``v - v_r = s`` this is
``Y_rnea(q, v - s/2, a_r) - Y_rnea,0(q, s/2, 0)``. Exact; ``tests/test_baselines.py`` checks it
against ``M a_r + C(q, v) v_r + G`` from the explicit matrices.

Parameters and projection. ``theta`` stacks Pinocchio's dynamic parameters, 10 per body
(:data:`~.pseudo_inertia.PARAMETERS_PER_BODY`). It starts from the nominal model, which knows no
payload. After every step each body's estimate is projected onto the physically consistent set of
Wensing, Kim and Slotine (2017), ``J >= 0`` for its pseudo-inertia matrix ``J``
(:func:`~.pseudo_inertia.project_consistent`, which the module :mod:`.pseudo_inertia` explains).

Discretization: one explicit Euler step per control period, ``theta_{k+1} = P(theta_k - dt Gamma
Y_k^T s_k)``, with ``Y_k`` and ``s_k`` the regressor and surface at sample ``k``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import Controller, gain_vector, scalar_parameter
from nnsmc_pin.controllers.computed_torque import require_vector_space
from nnsmc_pin.controllers.pseudo_inertia import (
    DEFAULT_MIN_MASS,
    PARAMETERS_PER_BODY,
    project_consistent,
)
from nnsmc_pin.controllers.sliding_surface import slope_surface
from nnsmc_pin.controllers.table2 import TABLE2_ROBUST_GAIN, TABLE2_SLOPE, table2_gain
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.trajectory import ReferenceSample

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

DEFAULT_MASS_RATE = 2.0
"""Default Gamma of the masses [kg^2 / (N m s)]: ``m' = -Gamma_m Y_m^T s``, so a surface error of
1 rad/s against a regressor column of 1 N m/kg moves a mass by 2 kg/s. Our choice, from
``paper-exp``: 0.1, 0.5, 2, 5 and 20 all adapt stably there; 2 is where the post-payload RMSE of
joint 2 is about 10 times below SMC's without a stiff adaptation loop."""
DEFAULT_LENGTH_SCALE = 0.5
"""Default length L [m] that scales Gamma: ``Gamma_h = Gamma_m L^2``, ``Gamma_I = Gamma_m L^4``."""


@dataclass(frozen=True)
class SlotineLiSpec:
    """The kernel record of Slotine-Li (``slotine_li.hpp``).

    ``parameters`` are theta at the start of the run (10 per body), ``log_masses`` whether the bodies are
    the joints' (their masses are the logged gains).
    """

    slope: Vector
    damping: Vector
    adaptation_gain: Vector
    parameters: Vector
    min_mass: float
    min_eigenvalue: float
    dt: float
    log_masses: bool


@dataclass(frozen=True)
class SlotineLiState:
    """The adapted state after a kernel run: theta, 10 per body."""

    parameters: Vector


class SlotineLiController(Controller):
    """Slotine-Li adaptive computed torque, ``tau = Y theta^ - K_D s``, see the module docstring.

    Defaults make it comparable with our SMC: ``Lambda`` is SMC's slope and ``K_D`` its robust gain
    (Table 2), so with the adaptation frozen at the nominal parameters it equals eq. (14) without
    the switching term.

    Args:
        robot: Nominal model, eq. (2); the initial estimate ``theta^_0``.
        dt: Control period [s], the adaptation step.
        slope: Lambda [1/s], > 0. Shape () or (nv,). Default Table 2's SMC slope.
        damping: K_D [N m s/rad], > 0. Shape () or (nv,). Default Table 2's SMC robust gain.
        adaptation_gain: Gamma, the diagonal of the adaptation gain, >= 0. Shape () (the mass
            gain Gamma_m, scaled per parameter as below), (10,) (the same for every body) or
            (10 nb,). Default ``Gamma_m = 2`` with ``Gamma_h = Gamma_m L^2`` for the first
            moments and ``Gamma_m L^4`` for the rotational inertias, so that the Lyapunov weight
            of the parameter error is dimensionally consistent.
        length_scale: L [m], > 0, used to scale a scalar ``adaptation_gain``. Default 0.5 m,
            about the paper's link lengths.
        min_mass: Lower bound of each estimated body mass [kg], >= 0. Default 1 g.
        min_eigenvalue: Lower bound of the pseudo-inertia eigenvalues, >= 0. Default 0 (the
            point-mass links of the paper's model are on the boundary, ``J`` of rank 1).
    """

    name = "slotine_li"
    torque_jumps = True  # the parameter estimate steps at each control instant
    gain_bounds = {"slope": "> 0", "damping": "> 0", "adaptation_gain": ">= 0"}

    def __init__(
        self,
        robot: RobotModel,
        dt: float,
        slope: ArrayLike | None = None,
        damping: ArrayLike | None = None,
        adaptation_gain: ArrayLike = DEFAULT_MASS_RATE,
        length_scale: float = DEFAULT_LENGTH_SCALE,
        min_mass: float = DEFAULT_MIN_MASS,
        min_eigenvalue: float = 0.0,
    ):
        super().__init__(robot, dt)
        require_vector_space(robot)
        n = robot.nv
        self.slope = gain_vector(table2_gain(slope, TABLE2_SLOPE, "slope", n), "slope", n)
        self.damping = gain_vector(table2_gain(damping, TABLE2_ROBUST_GAIN, "damping", n), "damping", n)
        model = robot.model
        self.bodies = model.njoints - 1
        size = PARAMETERS_PER_BODY * self.bodies
        length = float(gain_vector(length_scale, "length_scale", 1)[0])
        try:
            gain = np.asarray(adaptation_gain, dtype=float)
        except (TypeError, ValueError) as e:
            raise ConfigurationError(
                f"Gain adaptation_gain must be numeric, got {adaptation_gain!r}."
            ) from e
        if gain.ndim == 0:
            pattern = float(gain) * np.array([1.0] + [length**2] * 3 + [length**4] * 6)
            gain = np.tile(pattern, self.bodies)
        elif gain.shape == (PARAMETERS_PER_BODY,):
            gain = np.tile(gain, self.bodies)
        self.adaptation_gain = gain_vector(gain, "adaptation_gain", size, allow_zero=True)
        self.length_scale = length
        self.min_mass = scalar_parameter(min_mass, "min_mass", "a mass bound [kg]", 0.0)
        self.min_eigenvalue = scalar_parameter(
            min_eigenvalue, "min_eigenvalue", "a bound of the pseudo-inertia eigenvalues", 0.0
        )
        nominal = np.concatenate(
            [np.asarray(model.inertias[j].toDynamicParameters()) for j in range(1, model.njoints)]
        )
        self.nominal_parameters = project_consistent(nominal.copy(), self.min_mass, self.min_eigenvalue)
        self._model = model
        self._data = model.createData()
        self._model_no_gravity = model.copy()
        self._model_no_gravity.gravity = pin.Motion.Zero()
        self._data_no_gravity = self._model_no_gravity.createData()
        self._zero = np.zeros(n)
        self.parameters = self.nominal_parameters.copy()

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(slope={self.slope.tolist()}, damping={self.damping.tolist()}, "
            f"adaptation_gain={self.adaptation_gain[:PARAMETERS_PER_BODY].tolist()} (body 1), "
            f"min_mass={self.min_mass}, min_eigenvalue={self.min_eigenvalue}, dt={self.dt})"
        )

    def reset(self) -> None:
        """Restore the nominal parameter estimate."""
        self.parameters = self.nominal_parameters.copy()

    def regressor(self, q: Vector, v: Vector, v_r: Vector, a_r: Vector) -> Matrix:
        """``Y`` with ``Y theta = M(q) a_r + C(q, v) v_r + G(q)``. Shape (nv, 10 nb)."""
        return self._regressor(q, v, v - v_r, a_r)

    def _regressor(self, q: Vector, v: Vector, difference: Vector, a_r: Vector) -> Matrix:
        # Polarization of C(q, x) x, see the module docstring; difference = v - v_r.
        half = 0.5 * difference
        Y = pin.computeJointTorqueRegressor(self._model, self._data, q, v - half, a_r).copy()
        Y -= pin.computeJointTorqueRegressor(
            self._model_no_gravity, self._data_no_gravity, q, half, self._zero
        )
        return Y

    def _terms(self, q: Vector, v: Vector, ref: ReferenceSample) -> tuple[Matrix, Vector]:
        s, edot = slope_surface(self.slope, q, v, ref)
        return self._regressor(q, v, s, ref.a - self.slope * edot), s  # v - v_r = s

    def sliding_surface(self, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """``s = e' + Lambda e`` [rad/s]. Shape (nv,)."""
        return slope_surface(self.slope, q, v, ref)[0]

    def torque(self, t: float, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """``Y(q, v, v_r, a_r) theta^ - K_D s`` [N m]. Shape (nv,)."""
        Y, s = self._terms(q, v, ref)
        tau = Y @ self.parameters
        tau -= self.damping * s
        return tau

    def update(self, t: float, q: Vector, v: Vector, ref: ReferenceSample, tau: Vector) -> None:
        """``theta^ <- P(theta^ - dt Gamma Y^T s)``: one Euler step, then the projection."""
        Y, s = self._terms(q, v, ref)
        self.parameters -= self.dt * self.adaptation_gain * (Y.T @ s)
        project_consistent(self.parameters, self.min_mass, self.min_eigenvalue)

    def masses(self) -> Vector:
        """Estimated mass of every body [kg]. Shape (nb,)."""
        return self.parameters[::PARAMETERS_PER_BODY].copy()

    def adapted_gains(self) -> dict[str, Vector]:
        """``mass``: the estimated body masses [kg], shape (nv,), when there is one body per joint."""
        if self.bodies != self.robot.nv:
            return {}
        return {"mass": self.masses()}

    def kernel_spec(self) -> SlotineLiSpec:
        """What the kernel's ``slotine_li.hpp`` runs (:mod:`nnsmc_pin.boundary`)."""
        return SlotineLiSpec(
            slope=self.slope,
            damping=self.damping,
            adaptation_gain=self.adaptation_gain,
            parameters=self.parameters,
            min_mass=self.min_mass,
            min_eigenvalue=self.min_eigenvalue,
            dt=self.dt,
            log_masses=self.bodies == self.robot.nv,
        )

    def restore_state(self, state: SlotineLiState) -> None:
        """Take the adapted state a kernel run ended with, as after a Python run."""
        parameters = np.array(state.parameters, dtype=float)
        if parameters.shape != self.parameters.shape:
            raise ConfigurationError(
                f"Slotine-Li parameters of shape {parameters.shape}, expected {self.parameters.shape}."
            )
        self.parameters = parameters
