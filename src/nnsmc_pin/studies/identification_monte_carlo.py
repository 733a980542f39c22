"""The identification study's Monte Carlo: each seed's run identified by every estimator, and scored.

Issue 27 §2. One excitation (a finite Fourier series designed once for the robot,
:func:`~nnsmc_pin.identification.design_excitation`) is run in closed loop by the
scenario's loop (its plant, its friction, its sampled SMC at 1 kHz, no payload), logged, and
identified, once per seed. A seed draws the measurement noise of that run:

- the arm (``paper-exp``, ``ur5-sim``): the encoders quantize the positions (20000 counts per
  revolution, the paper's E40H6-5000 in x4 quadrature) and add white position noise
  (:attr:`NoiseModel.position_noise`); the logged joint torque gets white noise of
  :attr:`NoiseModel.torque_noise` times each joint's RMS torque (a torque or current sensor);
- the bench (``paper-bench``): the same encoders, and the joint torque is not logged but computed
  from the two chamber pressure sensors of each actuator, each with white noise of
  :attr:`NoiseModel.pressure_noise` [Pa] (the bench's ``pressure_noise`` example, 0.1 bar), through
  the actuators' areas and, for joint 3, the cylinder's Jacobian
  (:func:`~nnsmc_pin.identification.from_result`).

What is scored, per seed and estimator:

- **base-parameter error**: ``||beta^ - beta||_2 / ||beta||_2`` over the *inertial* base parameters
  (friction excluded), ``beta = K pi`` of the true robot's full parameters
  (:class:`~nnsmc_pin.identification.base_parameters.BaseParameters`), in SI units as they come
  (kg, kg m, kg m^2);
- **consistent**: every body's pseudo-inertia positive semi-definite and the triangle inequalities
  (:func:`~nnsmc_pin.identification.parameters.consistency`); for weighted least squares, whose
  estimate is of the base parameters only, the full parameters nearest the nominal URDF's that
  give those base parameters;
- **held-out torque error**: the last :attr:`IdentificationCase.holdout` of the run's samples are
  not fitted; on them ``||W beta^ - tau||_2 / ||tau||_2`` over all joints, against the measured
  (noisy, filtered) torque and against the true model's torque ``W beta``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import NnsmcError, SimulationDivergedError
from nnsmc_pin.identification import (
    BaseParameters,
    Estimate,
    ExcitationDesign,
    FrictionParameters,
    InertialParameters,
    from_result,
    identify,
    predict,
)
from nnsmc_pin.model.robot import RobotModel, load_robot
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.studies.identification_runs import (
    IdentificationCase,
    excitation_design,
    noisy_result,
    run_excitation,
)

Vector = NDArray[np.float64]

DEFAULT_ESTIMATOR = "log_cholesky"
"""The estimator whose model the closed loop uses: consistent, and no solver beyond scipy."""

ZERO_PARAMETER = 1e-12
"""A true base parameter below this [SI] is 0 (the paper's point masses have no products of inertia)."""


@dataclass(frozen=True)
class EstimatorScore:
    """One estimator on one seed's run.

    Attributes:
        error: Relative error of the inertial base parameters (module docstring).
        consistent: Whether the estimate is physically consistent.
        holdout_measured: Held-out relative torque error against the measured torque.
        holdout_true: Held-out relative torque error against the true model's torque.
        unidentified: The base parameters whose relative standard error is above the threshold
            (:class:`~nnsmc_pin.identification.identifiability.IdentifiabilityReport`).
        estimate: The estimator's result.
    """

    error: float
    consistent: bool
    holdout_measured: float
    holdout_true: float
    unidentified: tuple[str, ...]
    estimate: Estimate = field(repr=False)


@dataclass(frozen=True)
class SeedOutcome:
    """One seed: its scores by estimator, or why it has none.

    Attributes:
        seed: The noise seed.
        scores: By estimator name.
        failed: The divergence or fit error, or "".
    """

    seed: int
    scores: dict[str, EstimatorScore]
    failed: str = ""


@dataclass(frozen=True)
class EstimatorSummary:
    """An estimator over the seeds that were scored."""

    estimator: str
    median: float
    p95: float
    consistent: float
    holdout_measured: float
    holdout_true: float
    seeds: int


@dataclass(frozen=True)
class MonteCarloResult:
    """The Monte Carlo of one case: every seed, the truth, the design."""

    case: IdentificationCase
    robot: str
    base: BaseParameters
    truth: Vector
    design: ExcitationDesign
    outcomes: tuple[SeedOutcome, ...]

    def summary(self, estimator: str) -> EstimatorSummary:
        """Median and p95 of the base-parameter error, share consistent, median held-out errors."""
        scores = [o.scores[estimator] for o in self.outcomes if estimator in o.scores]
        if not scores:
            nan = math.nan
            return EstimatorSummary(estimator, nan, nan, nan, nan, nan, 0)
        errors = np.array([s.error for s in scores])
        return EstimatorSummary(
            estimator,
            float(np.median(errors)),
            float(np.percentile(errors, 95)),
            float(np.mean([s.consistent for s in scores])),
            float(np.median([s.holdout_measured for s in scores])),
            float(np.median([s.holdout_true for s in scores])),
            len(scores),
        )

    def unidentified(self, estimator: str = DEFAULT_ESTIMATOR) -> dict[str, float]:
        """Each base parameter that some seed's ``estimator`` fit did not identify: the seeds' share."""
        scores = [o.scores[estimator] for o in self.outcomes if estimator in o.scores]
        names = dict.fromkeys(name for score in scores for name in score.unidentified)
        return {name: float(np.mean([name in s.unidentified for s in scores])) for name in names}

    def lines(self) -> list[str]:
        """The table of the summaries, one row per estimator, and the seeds that failed."""
        failed = [o for o in self.outcomes if o.failed]
        lines = [
            f"{self.case.scenario} ({self.robot}): {len(self.outcomes)} seeds, "
            f"{self.base.rank} base parameters ({self.inertial_count} inertial), "
            f"{self.case.duration:g} s runs, held-out {100 * self.case.holdout:g} %",
            "",
            "| estimator | base-parameter error, median | p95 | consistent | held-out torque error, "
            "vs measured | vs true model |",
            "|---|---:|---:|---:|---:|---:|",
        ]
        for name in self.case.estimators:
            s = self.summary(name)
            lines.append(
                f"| `{name}` | {s.median:.2e} | {s.p95:.2e} | {100 * s.consistent:.0f} % | "
                f"{s.holdout_measured:.4f} | {s.holdout_true:.4f} |"
            )
        estimator = (
            DEFAULT_ESTIMATOR if DEFAULT_ESTIMATOR in self.case.estimators else self.case.estimators[0]
        )
        shares = self.unidentified(estimator)
        true_beta = dict(zip(self.base.names, self.base.of(self.truth), strict=True))
        friction = {name for i, name in enumerate(self.base.names) if self.base.is_friction(i)}
        zero = [
            name for name in shares if name not in friction and abs(true_beta[name]) < ZERO_PARAMETER
        ]

        def listed(names: list[str]) -> str:
            return ", ".join(f"{name} {100 * shares[name]:.0f} %" for name in names) or "none"

        lines += [
            "",
            f"not identified by `{estimator}` (relative standard error >= 10 %), share of the seeds:",
            f"- friction: {listed([name for name in shares if name in friction])}",
            f"- inertial: {listed([n for n in shares if n not in friction and n not in zero])}",
            f"- inertial, true value 0 (a relative error of an estimate of 0 is undefined): {len(zero)} "
            f"of {self.inertial_count}",
        ]
        lines += [f"seed {o.seed}: {o.failed}" for o in failed]
        return lines

    @property
    def inertial_count(self) -> int:
        """Number of inertial base parameters."""
        return int(np.sum(inertial_rows(self.base)))


def inertial_rows(base: BaseParameters) -> NDArray[np.bool_]:
    """Which base parameters are inertial (not a friction coefficient). Shape (r,)."""
    return np.array([not base.is_friction(i) for i in range(base.rank)])


def true_parameters(robot: RobotModel, scenario: Scenario, friction: bool) -> InertialParameters:
    """The true robot's full parameters, with the scenario's friction when ``friction``."""
    joint_friction = (
        FrictionParameters(scenario.viscous_friction, scenario.coulomb_friction) if friction else None
    )
    return InertialParameters.from_robot(robot, joint_friction)


def score_run(
    result: SimulationResult,
    robot: RobotModel,
    base: BaseParameters,
    truth: Vector,
    case: IdentificationCase,
) -> dict[str, EstimatorScore]:
    """Identify one logged run with every estimator of the case and score each estimate.

    Each fit is :func:`~nnsmc_pin.identification.identify.identify` (as ``nnsmc-pin identify``
    runs it) on the log without its first half period.
    """
    data = from_result(result)
    settled = data.window(int(np.searchsorted(data.t, data.t[0] + 0.5 * case.period)), data.samples)
    true_beta = base.of(truth)
    inertial = inertial_rows(base)
    scores = {}
    for name in case.estimators:
        fit = identify([settled], robot, name, case.friction, case.cutoff, case.holdout, case.stride)
        held, predicted = fit.holdout[0], fit.predicted[0]
        true_torque = predict(dataclasses.replace(fit.estimate, beta=true_beta), robot, held)
        error = fit.estimate.beta[inertial] - true_beta[inertial]
        scores[name] = EstimatorScore(
            error=float(np.linalg.norm(error) / np.linalg.norm(true_beta[inertial])),
            consistent=fit.estimate.consistent,
            holdout_measured=_relative(predicted, held.tau),
            holdout_true=_relative(predicted, true_torque),
            unidentified=tuple(p.name for p in fit.report.unidentified),
            estimate=fit.estimate,
        )
    return scores


def _relative(predicted: NDArray[np.float64], reference: NDArray[np.float64]) -> float:
    return float(np.linalg.norm(predicted - reference) / np.linalg.norm(reference))


Progress = Callable[[str, float], None]
"""Called with ``(stage, fraction done)``: ``"simulate"``, then ``"identify"``."""


def monte_carlo(
    case: IdentificationCase,
    seeds: Sequence[int] = range(100),
    engine: str = "auto",
    threads: int | None = None,
    progress: Progress | None = None,
    design: ExcitationDesign | None = None,
) -> MonteCarloResult:
    """Run the excitation once per seed, identify each run, score every estimator.

    Args:
        case: The configuration.
        seeds: The noise seeds.
        engine: As :func:`~nnsmc_pin.simulation.simulator.simulate`.
        threads: The native batch's threads (all cores by default).
        progress: Progress callback.
        design: The excitation; :func:`excitation_design` when None.

    Returns:
        Every seed's outcome; a run that diverged or a fit that failed is an outcome with its
        message, not an exception.
    """
    scenario = load_scenario(case.scenario)
    robot = load_robot(scenario.robot)
    design = design or excitation_design(case)
    base = BaseParameters.of_robot(robot, case.friction)
    truth = true_parameters(robot, scenario, case.friction).vector()
    report = None if progress is None else (lambda fraction: progress("simulate", fraction))
    results = run_excitation(case, seeds, design, None, engine, threads, report)
    outcomes = []
    for index, (seed, result) in enumerate(zip(seeds, results, strict=True)):
        if isinstance(result, SimulationDivergedError):
            outcomes.append(SeedOutcome(seed, {}, f"the excitation run diverged: {result}"))
            continue
        try:
            scores = score_run(noisy_result(result, case.noise, seed), robot, base, truth, case)
            outcomes.append(SeedOutcome(seed, scores))
        except NnsmcError as e:
            outcomes.append(SeedOutcome(seed, {}, f"the fit failed: {e}"))
        if progress is not None:
            progress("identify", (index + 1) / len(results))
    return MonteCarloResult(case, robot.name, base, truth, design, tuple(outcomes))
