"""Plant sensitivity ``dq_i/dtau_i``, the factor every NNSMC gradient contains, eq. (30)-(39).

Two estimators share the :class:`PlantSensitivity` interface:

- :class:`ModelSensitivity` (the **default**): the nominal model's one-step response of ``q`` to a
  torque held over one control period, ``dq_{k+1}/dtau_k = dt^2 / 2 diag(M^-1(q))``. Pinocchio's
  ``computeABADerivatives`` gives ``dqdd/dtau = M^-1`` exactly; ``computeMinverse`` gives the same
  matrix more cheaply.
- :class:`FiniteDifferenceSensitivity`: the paper's ratio ``Delta q_i / Delta tau_i`` of consecutive
  samples, made safe: regularized when ``Delta tau -> 0``, clipped to the physical sign, and
  low-pass filtered.

Why the model is the default: :func:`nnsmc_pin.studies.sensitivity_study.compare_sensitivities`
runs a closed loop and scores both against the plant's true one-step sensitivity
(``tests/test_sensitivity.py``). On the paper's robot
with a 2 kg payload the model ignores, Table 2 friction and 1e-5 rad position noise, the model has
the right sign at every sample and a median error of 13-28 % (the payload's inertia). The ratio
mostly measures ``v dt / Delta tau``, the motion already under way, not the effect of the torque:
its median is 85-1400 times the true value; without noise it is negative so often that the
clipped, filtered estimate sits at 0 and the adaptation never starts. Print the table with
``print(compare_sensitivities(robot, ...).table())``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from nnsmc_pin.controllers.base import gain_vector
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.validation import check_scalar, positive_time

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class ModelSensitivitySpec:
    """The kernel record of :class:`ModelSensitivity` (``sensitivity.hpp``): ``dt^2 / 2`` [s^2]."""

    scale: float


@dataclass(frozen=True)
class FiniteDifferenceSensitivitySpec:
    """The kernel record of :class:`FiniteDifferenceSensitivity` (``sensitivity.hpp``).

    Its parameters (``regularization_squared`` is ``regularization**2`` as Python computes it),
    and its state (``estimate`` and the history ``q_previous``, ``tau_previous``, ``tau_before``,
    each shape (nv,), of which ``observed`` = 0, 1 or 2 samples are known; a sample not yet seen
    is None), so a run continues where the last one ended.
    """

    regularization_squared: float
    regularization: float
    bound: float
    smoothing: float
    sign_only: bool
    estimate: Vector
    q_previous: Vector | None
    tau_previous: Vector | None
    tau_before: Vector | None
    observed: int


SensitivitySpec = ModelSensitivitySpec | FiniteDifferenceSensitivitySpec
"""The closed set of the built-in sensitivities' records (``sensitivity.hpp``'s variant)."""


class PlantSensitivity(ABC):
    """Estimate of the diagonal plant sensitivity ``dq_i/dtau_i`` over one control period.

    :meth:`sensitivity` reads the estimate without changing it; :meth:`observe` records one
    measured sample (a no-op for model-based estimators).
    """

    name: ClassVar[str]
    """Short name used in comparison tables."""

    def reset(self) -> None:
        """Forget every observed sample."""

    @abstractmethod
    def sensitivity(self, q: Vector) -> Vector:
        """``dq_{k+1,i}/dtau_{k,i}`` [rad/(N m)] at measured ``q``. Shape (nv,)."""

    def observe(self, q: Vector, tau: Vector) -> None:
        """Record the measured ``q`` [rad] and the torque ``tau`` [N m] applied from now on."""


class ModelSensitivity(PlantSensitivity):
    """The nominal model's one-step sensitivity ``dt^2 / 2 diag(M^-1(q))`` (the default).

    This is the exact response of ``q`` after one period ``dt`` to a change of a torque held over
    that period (zero-order hold), to first order in ``dt``, for the nominal model. The diagonal of
    ``M^-1`` is positive, so the sign is always right.

    Args:
        robot: The nominal model.
        dt: Control period [s], > 0.
    """

    name: ClassVar[str] = "model"

    def __init__(self, robot: RobotModel, dt: float):
        self.dt = positive_time(dt, "Control period dt")
        self.robot = robot
        self._model = robot.model
        self._data = robot.model.createData()
        self.scale = 0.5 * self.dt**2
        """``dt^2 / 2`` [s^2]."""

    def __repr__(self) -> str:
        return f"ModelSensitivity(dt={self.dt})"

    def kernel_spec(self) -> ModelSensitivitySpec:
        """What the kernel's ``sensitivity.hpp`` runs: the model's (:mod:`nnsmc_pin.boundary`)."""
        return ModelSensitivitySpec(scale=self.scale)

    def sensitivity(self, q: Vector) -> Vector:
        """``dt^2 / 2 diag(M^-1(q))`` [rad/(N m)]. Shape (nv,)."""
        return self.scale * pin.computeMinverse(self._model, self._data, q).diagonal()


class FiniteDifferenceSensitivity(PlantSensitivity):
    """The paper's ratio ``Delta q_i / Delta tau_i``, regularized, clipped and filtered.

    At sample ``k`` the position step ``Delta q = q_k - q_{k-1}`` happened under the torque
    ``tau_{k-1}``, so it is paired with ``Delta tau = tau_{k-1} - tau_{k-2}`` (the paper leaves the
    pairing unstated; this one is causal). Each raw sample is

    ``r = Delta q Delta tau / (Delta tau^2 + epsilon^2)``   (``sign_only``: ``bound sign(...)``)

    which tends to ``Delta q / Delta tau`` for ``|Delta tau| >> epsilon`` and to 0 when
    ``Delta tau -> 0``. It is clipped to ``[0, bound]`` (``dq_i/dtau_i`` is a diagonal entry of a
    positive definite ``M^-1`` times a positive factor, so a negative ratio is noise or motion, and
    using it would reverse the gradient) and smoothed, ``S <- S + beta (r - S)``.

    Args:
        n: Number of joints.
        regularization: epsilon [N m], > 0. Default 1e-3 N m, about the torque change over one
            1 ms sample of the paper's trajectories.
        bound: Upper clip [rad/(N m)], > 0. Default 1e-3.
        smoothing: beta in (0, 1]; 1 means no filtering. Default 0.01 (about 100 samples).
        initial: Estimate before any sample [rad/(N m)], in [0, bound]. Default 0 (no adaptation
            until the estimator has seen data).
        sign_only: Use only the sign of ``Delta q Delta tau``, scaled by ``bound``.
    """

    name: ClassVar[str] = "finite-difference"

    def __init__(
        self,
        n: int,
        regularization: float = 1e-3,
        bound: float = 1e-3,
        smoothing: float = 0.01,
        initial: float = 0.0,
        sign_only: bool = False,
    ):
        if n < 1:
            raise ConfigurationError(f"Number of joints must be >= 1, got {n!r}.")
        self.regularization = float(gain_vector(regularization, "regularization", 1)[0])
        self.bound = float(gain_vector(bound, "bound", 1)[0])
        self.n = int(n)
        self.smoothing = check_scalar(
            smoothing, "smoothing", positive=True, maximum=1.0, what="a number in (0, 1]"
        )
        self.initial = check_scalar(
            initial,
            "initial",
            minimum=0.0,
            maximum=self.bound,
            what=f"a number in [0, bound={self.bound}]",
        )
        self.sign_only = bool(sign_only)
        self.reset()

    def __repr__(self) -> str:
        return (
            f"FiniteDifferenceSensitivity(n={self.n}, regularization={self.regularization}, "
            f"bound={self.bound}, smoothing={self.smoothing}, sign_only={self.sign_only})"
        )

    def reset(self) -> None:
        """Forget every sample; the estimate returns to ``initial``."""
        self._estimate = np.full(self.n, self.initial)
        self._q_previous: Vector | None = None
        self._tau_previous: Vector | None = None
        self._tau_before: Vector | None = None

    @property
    def estimate(self) -> Vector:
        """The filtered estimate [rad/(N m)], in ``[0, bound]``; a copy. Shape (nv,)."""
        return self._estimate.copy()

    @property
    def history(self) -> tuple[Vector | None, Vector | None, Vector | None]:
        """``(q_{k-1}, tau_{k-1}, tau_{k-2})`` of the last observed samples, None before them."""
        return self._q_previous, self._tau_previous, self._tau_before

    def kernel_spec(self) -> FiniteDifferenceSensitivitySpec:
        """What the kernel's ``sensitivity.hpp`` runs: the estimator and its state."""
        q_previous, tau_previous, tau_before = self.history
        return FiniteDifferenceSensitivitySpec(
            regularization_squared=self.regularization**2,
            regularization=self.regularization,
            bound=self.bound,
            smoothing=self.smoothing,
            sign_only=self.sign_only,
            estimate=self.estimate,
            q_previous=q_previous,
            tau_previous=tau_previous,
            tau_before=tau_before,
            observed=0 if q_previous is None else 1 if tau_before is None else 2,
        )

    def restore(
        self,
        estimate: Vector,
        history: tuple[Vector | None, Vector | None, Vector | None],
    ) -> None:
        """Set the estimate [rad/(N m)] and the :attr:`history`, e.g. after a native run."""
        self._estimate = np.array(estimate, dtype=float)
        self._q_previous, self._tau_previous, self._tau_before = (
            None if value is None else np.array(value, dtype=float) for value in history
        )

    def sensitivity(self, q: Vector) -> Vector:
        """The filtered estimate [rad/(N m)], in ``[0, bound]``. Shape (nv,)."""
        return self._estimate.copy()

    def raw_ratio(self, delta_q: Vector, delta_tau: Vector) -> Vector:
        """One regularized, clipped sample from ``Delta q`` [rad] and ``Delta tau`` [N m]."""
        if self.sign_only:
            product = delta_q * delta_tau
            ratio = np.where(np.abs(delta_tau) > self.regularization, self.bound * np.sign(product), 0.0)
        else:
            ratio = delta_q * delta_tau / (delta_tau * delta_tau + self.regularization**2)
        ratio = np.where(np.isfinite(ratio), ratio, 0.0)
        return np.clip(ratio, 0.0, self.bound)

    def observe(self, q: Vector, tau: Vector) -> None:
        """Update the estimate with the newest sample."""
        if self._q_previous is not None and self._tau_before is not None:
            assert self._tau_previous is not None
            ratio = self.raw_ratio(q - self._q_previous, self._tau_previous - self._tau_before)
            self._estimate += self.smoothing * (ratio - self._estimate)
        self._q_previous = np.array(q, dtype=float)
        self._tau_before = self._tau_previous
        self._tau_previous = np.array(tau, dtype=float)
