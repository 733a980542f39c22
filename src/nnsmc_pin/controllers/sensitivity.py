"""Plant sensitivity ``dq_i/dtau_i``, the factor every NNSMC gradient contains, eq. (30)-(39).

Two estimators share the :class:`PlantSensitivity` interface:

- :class:`ModelSensitivity` (the **default**): the nominal model's one-step response of ``q`` to a
  torque held over one control period, ``dq_{k+1}/dtau_k = dt^2 / 2 diag(M^-1(q))``. Pinocchio's
  ``computeABADerivatives`` gives ``dqdd/dtau = M^-1`` exactly; ``computeMinverse`` gives the same
  matrix more cheaply.
- :class:`FiniteDifferenceSensitivity`: the paper's ratio ``Delta q_i / Delta tau_i`` of consecutive
  samples, made safe: regularized when ``Delta tau -> 0``, clipped to the physical sign, and
  low-pass filtered.

Why the model is the default: :func:`compare_sensitivities` runs a closed loop and scores both
against the plant's true one-step sensitivity (``tests/test_sensitivity.py``). On the paper's robot
with a 2 kg payload the model ignores, Table 2 friction and 1e-5 rad position noise, the model has
the right sign at every sample and a median error of 13-28 % (the payload's inertia). The ratio
mostly measures ``v dt / Delta tau``, the motion already under way, not the effect of the torque:
its median is 85-1400 times the true value; without noise it is negative so often that the
clipped, filtered estimate sits at 0 and the adaptation never starts. Print the table with
``print(compare_sensitivities(robot, ...).table())``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import Controller, gain_vector
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.trajectory import ReferenceSample, SinusoidalReference

Vector = NDArray[np.float64]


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
        if not np.isfinite(dt) or dt <= 0.0:
            raise ConfigurationError(f"Control period dt must be a positive number [s], got {dt!r}.")
        self.dt = float(dt)
        self._model = robot.model
        self._data = robot.model.createData()
        self._scale = 0.5 * self.dt**2

    def __repr__(self) -> str:
        return f"ModelSensitivity(dt={self.dt})"

    def sensitivity(self, q: Vector) -> Vector:
        """``dt^2 / 2 diag(M^-1(q))`` [rad/(N m)]. Shape (nv,)."""
        return self._scale * pin.computeMinverse(self._model, self._data, q).diagonal()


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
        if not np.isfinite(smoothing) or not 0.0 < smoothing <= 1.0:
            raise ConfigurationError(f"smoothing must be in (0, 1], got {smoothing!r}.")
        if not np.isfinite(initial) or not 0.0 <= initial <= self.bound:
            raise ConfigurationError(f"initial must be in [0, bound={self.bound}], got {initial!r}.")
        self.n = int(n)
        self.smoothing = float(smoothing)
        self.initial = float(initial)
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


class SensitivityScore(NamedTuple):
    """How well one estimator tracks the true one-step sensitivity, per joint.

    Attributes:
        name: Estimator name.
        sign_agreement: Fraction of samples where the estimate has the true sign (a zero estimate
            counts as wrong: it stops the adaptation). Shape (nv,).
        median_relative_error: Median of ``|S_est - S_true| / |S_true|``. Shape (nv,).
        median_ratio: Median of ``S_est / S_true`` (1 is perfect). Shape (nv,).
    """

    name: str
    sign_agreement: Vector
    median_relative_error: Vector
    median_ratio: Vector


@dataclass(frozen=True)
class SensitivityComparison:
    """Scores of several estimators on one closed-loop run.

    Attributes:
        scores: One score per estimator.
        true_median: Median true sensitivity ``dq_{k+1,i}/dtau_{k,i}`` [rad/(N m)]. Shape (nv,).
    """

    scores: tuple[SensitivityScore, ...]
    true_median: Vector

    @property
    def best(self) -> str:
        """Name of the estimator with the smallest worst-joint median relative error."""
        return min(self.scores, key=lambda score: float(np.max(score.median_relative_error))).name

    def table(self) -> str:
        """A plain-text table, one line per estimator and joint."""
        lines = [f"{'estimator':<20} {'joint':>5} {'sign ok':>8} {'med rel err':>12} {'med ratio':>11}"]
        for score in self.scores:
            for j in range(len(score.sign_agreement)):
                lines.append(
                    f"{score.name:<20} {j + 1:>5} {score.sign_agreement[j]:>8.1%} "
                    f"{score.median_relative_error[j]:>12.3g} {score.median_ratio[j]:>11.3g}"
                )
        lines.append(f"true one-step sensitivity, median per joint [rad/(N m)]: {self.true_median}")
        return "\n".join(lines)


def compare_sensitivities(
    robot: RobotModel,
    plant: RobotModel | None = None,
    estimators: Mapping[str, PlantSensitivity] | None = None,
    controller: Controller | None = None,
    reference: Callable[[float], ReferenceSample] | None = None,
    duration: float = 2.0,
    dt: float = 1e-3,
    viscous_friction: ArrayLike = 0.0,
    coulomb_friction: ArrayLike = 0.0,
    noise_std: float = 0.0,
    substeps: int = 2,
    probe: float = 1e-3,
    seed: int = 0,
) -> SensitivityComparison:
    """Score sensitivity estimators against the true one-step sensitivity of a plant.

    A controller (SMC on ``robot`` by default) tracks ``reference`` on ``plant`` (``robot`` by
    default) with joint friction ``tau_f = f1 q' + f2 sign(q')``, integrated by classical RK4
    with ``substeps`` substeps per control period and a zero-order-hold torque. The controller and
    the estimators see ``q`` with Gaussian noise and ``q'`` by backward difference of the noisy
    ``q``. At every sample, the true sensitivity is the central difference of the plant's ``q``
    after one period with respect to each held torque, with step ``probe`` [N m].

    This is a self-contained test rig for choosing the default estimator, not the simulator.

    Args:
        robot: Nominal model (for the controller and :class:`ModelSensitivity`).
        plant: True plant; ``robot`` by default.
        estimators: Estimators by name; by default the model and the finite-difference ratio.
        controller: Closed-loop controller; :class:`SlidingModeController` with Table 2 gains.
        reference: ``t -> ReferenceSample``; by default a 0.3 rad, 4 s sinusoid about 0.5 rad.
        duration: Run length [s].
        dt: Control period [s].
        viscous_friction: f1 [N m s/rad], >= 0. Shape () or (nv,).
        coulomb_friction: f2 [N m], >= 0. Shape () or (nv,).
        noise_std: Standard deviation of the position noise [rad], >= 0.
        substeps: Integrator substeps per control period, >= 1.
        probe: Torque step of the central difference [N m], > 0.
        seed: Seed of the noise.

    Returns:
        One score per estimator.
    """
    n = robot.nv
    plant = plant or robot
    if not np.isfinite(duration) or duration <= 0.0 or not np.isfinite(dt) or dt <= 0.0:
        raise ConfigurationError(f"duration and dt must be > 0 [s], got {duration!r} and {dt!r}.")
    if substeps < 1 or not np.isfinite(noise_std) or noise_std < 0.0 or not probe > 0.0:
        raise ConfigurationError(
            f"Need substeps >= 1, noise_std >= 0 and probe > 0; got {substeps!r}, {noise_std!r}, "
            f"{probe!r}."
        )
    f1 = gain_vector(viscous_friction, "viscous_friction", n, allow_zero=True)
    f2 = gain_vector(coulomb_friction, "coulomb_friction", n, allow_zero=True)
    if estimators is None:
        estimators = {
            ModelSensitivity.name: ModelSensitivity(robot, dt),
            FiniteDifferenceSensitivity.name: FiniteDifferenceSensitivity(n),
        }
    controller = controller or SlidingModeController(robot, dt)
    reference = reference or SinusoidalReference(
        np.full(n, 0.5), np.full(n, 0.3), np.full(n, 4.0), np.zeros(n)
    )
    for estimator in estimators.values():
        estimator.reset()
    controller.reset()
    rng = np.random.default_rng(seed)
    model, data = plant.model, plant.model.createData()
    h = dt / substeps

    def acceleration(q: Vector, v: Vector, tau: Vector) -> Vector:
        return pin.aba(model, data, q, v, tau - f1 * v - f2 * np.sign(v))

    def plant_step(q: Vector, v: Vector, tau: Vector) -> tuple[Vector, Vector]:
        # RK4: its one-step dq/dtau is dt^2/2 M^-1 up to O(h^3); semi-implicit Euler would add a
        # bias of 1/substeps and blur the comparison.
        for _ in range(substeps):
            a1 = acceleration(q, v, tau)
            v2 = v + 0.5 * h * a1
            a2 = acceleration(q + 0.5 * h * v, v2, tau)
            v3 = v + 0.5 * h * a2
            a3 = acceleration(q + 0.5 * h * v2, v3, tau)
            v4 = v + h * a3
            a4 = acceleration(q + h * v3, v4, tau)
            q = q + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
            v = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        return q, v

    start = reference(0.0)
    q, v = start.q.copy(), start.v.copy()
    steps = int(round(duration / dt))
    truth = np.empty((steps, n))
    estimates = {name: np.empty((steps, n)) for name in estimators}
    q_measured_previous = q + noise_std * rng.standard_normal(n)
    for k in range(steps):
        t = k * dt
        q_measured = q + noise_std * rng.standard_normal(n)
        v_measured = v if k == 0 else (q_measured - q_measured_previous) / dt
        q_measured_previous = q_measured
        ref = reference(t)
        tau = controller.torque(t, q_measured, v_measured, ref)
        controller.update(t, q_measured, v_measured, ref, tau)
        for name, estimator in estimators.items():
            estimates[name][k] = estimator.sensitivity(q_measured)
            estimator.observe(q_measured, tau)
        for j in range(n):
            bump = np.zeros(n)
            bump[j] = probe
            q_plus, _ = plant_step(q, v, tau + bump)
            q_minus, _ = plant_step(q, v, tau - bump)
            truth[k, j] = (q_plus[j] - q_minus[j]) / (2.0 * probe)
        q, v = plant_step(q, v, tau)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            raise ConfigurationError(
                f"The comparison's closed loop diverged at t = {t:.4f} s (q = {q}, v = {v}). Use "
                "a stabilizing controller or a smaller dt."
            )
    # Skip the estimators' start-up (a filter needs a few time constants).
    warm = min(steps // 5, 200)
    scores = []
    for name, values in estimates.items():
        est, true = values[warm:], truth[warm:]
        scores.append(
            SensitivityScore(
                name,
                np.mean(np.sign(est) == np.sign(true), axis=0),
                np.median(np.abs(est - true) / np.abs(true), axis=0),
                np.median(est / true, axis=0),
            )
        )
    return SensitivityComparison(tuple(scores), np.median(truth[warm:], axis=0))
