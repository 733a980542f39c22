"""Closed-loop study of plant-sensitivity estimators, the rig that chose the NNSMC default.

:func:`compare_sensitivities` runs a controller on a true :class:`~nnsmc_pin.plant.Plant` and scores each
:class:`~nnsmc_pin.controllers.sensitivity.PlantSensitivity` against the plant's true one-step
sensitivity ``dq_{k+1,i}/dtau_{k,i}``; see :mod:`nnsmc_pin.controllers.sensitivity` for the
findings. Print the table with ``print(compare_sensitivities(robot, ...).table())``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import Controller, gain_vector
from nnsmc_pin.controllers.sensitivity import (
    FiniteDifferenceSensitivity,
    ModelSensitivity,
    PlantSensitivity,
)
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.plant.friction import JointFriction
from nnsmc_pin.plant.plant import Plant
from nnsmc_pin.plant.runge_kutta import rk4_step
from nnsmc_pin.trajectory import ReferenceSample, SinusoidalReference
from nnsmc_pin.validation import check_scalar, positive_time

Vector = NDArray[np.float64]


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

    A controller (SMC on ``robot`` by default) tracks ``reference`` on the true :class:`Plant` of
    ``plant`` (``robot`` by default) with :class:`JointFriction` ``tau_f = f1 q' + f2 sign(q')``,
    integrated by :func:`rk4_step` with ``substeps`` substeps per control period and a
    zero-order-hold torque. The controller and the estimators see ``q`` with Gaussian noise and
    ``q'`` by backward difference of the noisy ``q``. At every sample, the true sensitivity is the
    central difference of the plant's ``q`` after one period with respect to each held torque,
    with step ``probe`` [N m].

    This is a self-contained test rig for choosing the default estimator, not the simulator.

    Args:
        robot: Nominal model (for the controller and :class:`ModelSensitivity`).
        plant: True plant; ``robot`` by default.
        estimators: Estimators by name; by default the model and the finite-difference ratio.
        controller: Closed-loop controller; :class:`SlidingModeController` with Table 2 gains.
        reference: ``t -> ReferenceSample``; by default a 0.3 rad, 4 s sinusoid about 0.5 rad.
        duration: Run length [s], > 0.
        dt: Control period [s], > 0.
        viscous_friction: f1 [N m s/rad], >= 0. Shape () or (nv,).
        coulomb_friction: f2 [N m], >= 0. Shape () or (nv,).
        noise_std: Standard deviation of the position noise [rad], >= 0.
        substeps: Integrator substeps per control period, >= 1.
        probe: Torque step of the central difference [N m], > 0.
        seed: Seed of the noise.

    Returns:
        One score per estimator.

    Raises:
        ConfigurationError: A non-positive or non-numeric duration or dt, substeps < 1, negative
            noise, a non-positive probe, friction of the wrong length, or a diverging loop.
    """
    n = robot.nv
    duration = positive_time(duration, "duration")
    dt = positive_time(dt, "dt")
    substeps = check_scalar(substeps, "substeps", integer=True, minimum=1)
    noise_std = check_scalar(noise_std, "noise_std", minimum=0.0, unit="rad")
    probe = check_scalar(probe, "probe", positive=True, unit="N m")
    friction = JointFriction(
        viscous=gain_vector(viscous_friction, "viscous_friction", n, allow_zero=True),
        coulomb=gain_vector(coulomb_friction, "coulomb_friction", n, allow_zero=True),
    )
    true_plant = Plant(plant or robot, friction=friction)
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
    h = dt / substeps
    accel = true_plant.accel

    def plant_step(q: Vector, v: Vector, tau: Vector) -> tuple[Vector, Vector]:
        # RK4: its one-step dq/dtau is dt^2/2 M^-1 up to O(h^3); semi-implicit Euler would add a
        # bias of 1/substeps and blur the comparison. The torque is held over the period.
        def held(t: float, q: Vector, v: Vector) -> Vector:
            return accel(q, v, tau)

        for i in range(substeps):
            q, v = rk4_step(held, i * h, q, v, h)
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
