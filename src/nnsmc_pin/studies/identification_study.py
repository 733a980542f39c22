"""Identification shown on the paper's arm and on another robot: a Monte Carlo over noise seeds.

Issue 27 §2. One excitation (a finite Fourier series designed once for the robot,
:func:`~nnsmc_pin.identification.excitation.design_excitation`) is run in closed loop by the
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
  (:func:`~nnsmc_pin.identification.data.from_result`).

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
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError, NnsmcError, SimulationDivergedError
from nnsmc_pin.identification import data as ident_data
from nnsmc_pin.identification.base_parameters import BaseParameters
from nnsmc_pin.identification.estimators import Estimate
from nnsmc_pin.identification.excitation import ExcitationDesign, ExcitationLimits, design_excitation
from nnsmc_pin.identification.excitation_scenario import closed_loop_check, sampled_gain
from nnsmc_pin.identification.identify import ESTIMATORS, identify, predict
from nnsmc_pin.identification.parameters import FrictionParameters, InertialParameters
from nnsmc_pin.model.robot import RobotModel, load_robot
from nnsmc_pin.plant.hydraulics.cylinder_actuator import CylinderActuator
from nnsmc_pin.plant.hydraulics.plant import HydraulicPlant
from nnsmc_pin.plant.measurement import PAPER_ENCODER_COUNTS
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.resolved_run import build_plant
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import execute_many
from nnsmc_pin.studies.experiment import controller_run
from nnsmc_pin.studies.identified_loop import LoopComparison, compare_nominals

Vector = NDArray[np.float64]

DEFAULT_ESTIMATOR = "log_cholesky"
"""The estimator whose model the closed loop uses: consistent, and no solver beyond scipy."""

ZERO_PARAMETER = 1e-12
"""A true base parameter below this [SI] is 0 (the paper's point masses have no products of inertia)."""


@dataclass(frozen=True)
class NoiseModel:
    """The measurement noise of an identification run; each seed draws its own samples.

    Attributes:
        counts_per_rev: Encoder counts per revolution (quantization); None for none.
        position_noise: White encoder noise, standard deviation [rad].
        torque_noise: White torque noise, standard deviation as a fraction of each joint's RMS
            logged torque [-]; the arm only.
        pressure_noise: White noise of each chamber pressure sensor, standard deviation [Pa];
            the bench only.
    """

    counts_per_rev: float | None = PAPER_ENCODER_COUNTS
    position_noise: float = 1e-4
    torque_noise: float = 0.02
    pressure_noise: float = 1e4


@dataclass(frozen=True)
class IdentificationCase:
    """One Monte Carlo configuration.

    Attributes:
        scenario: The scenario whose plant, friction, loop and controller gains run the excitation
            (a bundled name or a path); its reference and payload are replaced.
        noise: The measurement noise.
        controller: The law that tracks the excitation.
        period: The excitation's base period [s].
        harmonics: Its harmonics per joint.
        periods: Periods run and logged; the first half-period is not fitted (the loop settles).
        cutoff: Zero-phase low-pass cut-off of the filtering before differentiation [Hz].
        holdout: Fraction of the logged samples, at the end, held out of the fit.
        stride: Every ``stride``-th prepared sample is fitted
            (:func:`~nnsmc_pin.identification.data.prepare`).
        design_seed: Seed of the excitation design's start.
        sampled_margin: Whether the design also keeps ``nnsmc-pin excite``'s sampled-loop margin
            (``K dt M^-1 <= 0.3`` along the trajectory). Off by default: on the paper's arm that
            constraint left SLSQP at a design of condition number 1129 (28.8 without it, 10 s, 5
            harmonics) with a sixth of the motion; the closed-loop check, which every design must
            pass (bounded, unsaturated), keeps the loop safe either way.
        friction: Whether friction is identified with the inertias.
        estimators: Which of :data:`ESTIMATORS` to run.
    """

    scenario: str = "paper-exp"
    noise: NoiseModel = field(default_factory=NoiseModel)
    controller: str = "smc"
    period: float = 10.0
    harmonics: int = 5
    periods: float = 2.0
    cutoff: float = 10.0
    holdout: float = 0.25
    stride: int = 5
    design_seed: int = 0
    sampled_margin: bool = False
    friction: bool = True
    estimators: tuple[str, ...] = ESTIMATORS

    def __post_init__(self) -> None:
        unknown = [name for name in self.estimators if name not in ESTIMATORS]
        if unknown or not self.estimators:
            raise ConfigurationError(
                f"estimators must be among {list(ESTIMATORS)}, got {list(self.estimators)}."
            )
        if not 0.0 < self.holdout < 0.9:
            raise ConfigurationError(f"holdout must be a fraction in (0, 0.9), got {self.holdout!r}.")
        if not self.periods > 0.5:
            raise ConfigurationError(
                f"periods must be > 0.5 (the first half is not fitted), got {self.periods!r}."
            )

    @property
    def duration(self) -> float:
        """The run's length [s]."""
        return self.periods * self.period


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


def excitation_scenario(
    scenario: Scenario, design: ExcitationDesign, case: IdentificationCase
) -> Scenario:
    """``scenario`` tracking the excitation for the case's duration, without payload."""
    return dataclasses.replace(
        scenario,
        name=f"{scenario.name}-excitation",
        reference=design.excitation.reference(case.duration),
        duration=case.duration,
        payload=PayloadSchedule(np.zeros(1), np.zeros(1)),
        windows=None,
    )


def seed_scenario(scenario: Scenario, noise: NoiseModel, seed: int) -> Scenario:
    """``scenario`` with the encoders of ``noise`` drawing seed ``seed``."""
    measurement = {
        **(scenario.measurement or {}),
        "counts_per_rev": noise.counts_per_rev,
        "position_noise": noise.position_noise,
        "seed": seed,
    }
    return dataclasses.replace(scenario, measurement=measurement)


def noisy_result(result: SimulationResult, noise: NoiseModel, seed: int) -> SimulationResult:
    """``result`` with the seeded noise of the torque (arm) or pressure (bench) sensors added."""
    rng = np.random.default_rng([seed, 27])
    if "p_a" in result.signals:
        signals = dict(result.signals)
        for name in ("p_a", "p_b"):
            signals[name] = signals[name] + noise.pressure_noise * rng.standard_normal(
                signals[name].shape
            )
        return dataclasses.replace(result, signals=signals)
    scale = noise.torque_noise * np.sqrt(np.mean(result.tau**2, axis=0))
    return dataclasses.replace(result, tau=result.tau + scale * rng.standard_normal(result.tau.shape))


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
    data = ident_data.from_result(result)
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


EXCITATION_MARGIN = 0.1
"""The share of each joint's travel an excitation keeps off each end (as in ``ExcitationLimits``)."""


def excitation_limits(scenario: Scenario, robot: RobotModel) -> ExcitationLimits:
    """The robot's excitation limits, inside the bench actuators' end stops when it is a bench.

    The bench's cylinder reaches less of joint 3's range than the URDF gives (its stops sit at
    0.25-1.67 rad, the URDF's range is 0-1.69 rad): an excitation within the URDF's range would
    push on the stop, whose torque no regressor column models.
    """
    limits = ExcitationLimits.of_robot(robot, margin=EXCITATION_MARGIN)
    plant = build_plant(scenario, robot)
    if not isinstance(plant, HydraulicPlant):
        return limits
    travel = np.array(
        [
            np.sort(drive.cylinder.joint_angle(np.array(drive.stops)))
            if isinstance(drive, CylinderActuator)
            else np.array(drive.stops)
            for drive in plant.drives
        ]
    )
    span = travel[:, 1] - travel[:, 0]
    return ExcitationLimits(
        np.maximum(limits.lower, travel[:, 0] + EXCITATION_MARGIN * span),
        np.minimum(limits.upper, travel[:, 1] - EXCITATION_MARGIN * span),
        limits.velocity,
        limits.acceleration,
    )


def excitation_design(case: IdentificationCase) -> ExcitationDesign:
    """The case's excitation, designed within :func:`excitation_limits` for the regressor's conditioning.

    As ``nnsmc-pin excite`` designs it, with its closed-loop check (one period of the scenario's SMC
    on the candidate must stay bounded and unsaturated,
    :func:`~nnsmc_pin.identification.excitation_scenario.closed_loop_check`), and its sampled-loop
    margin on ``K dt M^-1`` when :attr:`IdentificationCase.sampled_margin`.
    """
    scenario = load_scenario(case.scenario)
    robot = load_robot(scenario.robot)
    return design_excitation(
        robot,
        excitation_limits(scenario, robot),
        period=case.period,
        harmonics=case.harmonics,
        seed=case.design_seed,
        friction=case.friction,
        check=lambda excitation: closed_loop_check(scenario, excitation, controller=case.controller),
        sampled_gain=sampled_gain(scenario, case.controller) if case.sampled_margin else None,
    )


def run_excitation(
    case: IdentificationCase,
    seeds: Sequence[int],
    design: ExcitationDesign | None = None,
    duration: float | None = None,
    engine: str = "auto",
    threads: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> list[SimulationResult | SimulationDivergedError]:
    """The excitation run in closed loop once per seed (noise-free logs; see :func:`noisy_result`).

    Args:
        case: The configuration.
        seeds: The encoders' noise seeds.
        design: The excitation; :func:`excitation_design` when None.
        duration: The runs' length [s]; the case's when None.
        engine: As :func:`~nnsmc_pin.simulation.simulator.simulate`.
        threads: The native batch's threads (all cores by default).
        progress: Called with the completed fraction of the runs.
    """
    scenario = load_scenario(case.scenario)
    robot = load_robot(scenario.robot)
    excitation = excitation_scenario(scenario, design or excitation_design(case), case)
    if duration is not None:
        excitation = dataclasses.replace(excitation, duration=duration)
    specs = [
        controller_run(seed_scenario(excitation, case.noise, seed), case.controller, robot)
        for seed in seeds
    ]
    return execute_many(specs, engine, threads, progress)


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


def identified_robot(result: MonteCarloResult, estimator: str = DEFAULT_ESTIMATOR) -> RobotModel:
    """The robot with the inertias ``estimator`` identified from the first scored seed's run."""
    for outcome in result.outcomes:
        if estimator in outcome.scores:
            full = outcome.scores[estimator].estimate.full
            if full is None:
                break
            return full.apply(load_robot(load_scenario(result.case.scenario).robot))
    raise ConfigurationError(
        f"No seed of {result.case.scenario!r} has a {estimator!r} estimate with full parameters; "
        "see the Monte Carlo's failed seeds."
    )


CASES = (
    IdentificationCase("paper-exp"),
    IdentificationCase("paper-bench"),
    IdentificationCase("ur5-sim"),
)
"""The study's cases: the paper arm on torque sources and on the bench, and the UR5."""

LOOP_SCENARIOS = ("paper-exp", "paper-bench")
"""The scenarios of the closed-loop comparison, each with the model identified on its own plant."""


@dataclass(frozen=True)
class IdentificationStudy:
    """The whole study: the Monte Carlo of each case and the closed loop on the identified models."""

    monte_carlo: tuple[MonteCarloResult, ...]
    loop: LoopComparison | None

    def lines(self) -> list[str]:
        """Every table of the study, as the docs page shows them."""
        lines: list[str] = []
        for result in self.monte_carlo:
            lines += [*result.lines(), ""]
        if self.loop is not None:
            lines += self.loop.lines()
        return lines


def run_study(
    seeds: Sequence[int] = range(100),
    cases: Sequence[IdentificationCase] = CASES,
    loop_scenarios: Sequence[str] = LOOP_SCENARIOS,
    loop_duration: float | None = None,
    engine: str = "auto",
    echo: Callable[[str], None] = print,
) -> IdentificationStudy:
    """Run the Monte Carlo of every case, then the closed loop, printing progress and the tables.

    Args:
        seeds: The noise seeds of every case.
        cases: The Monte Carlo cases.
        loop_scenarios: Scenarios of the closed-loop comparison; each needs a case of its name,
            whose first seed's :data:`DEFAULT_ESTIMATOR` model it runs. Empty: no closed loop.
        loop_duration: The closed-loop runs' length [s]; the scenarios' when None.
        engine: As :func:`~nnsmc_pin.simulation.simulator.simulate`.
        echo: Where the lines go.
    """
    results = []
    for case in cases:
        start = time.perf_counter()
        marks: dict[str, int] = {}

        def progress(stage: str, fraction: float, case: IdentificationCase = case) -> None:
            tenth = int(10 * fraction)
            if tenth > marks.get(stage, -1):
                marks[stage] = tenth
                echo(f"  {case.scenario}: {stage} {10 * tenth} % ({time.perf_counter() - start:.0f} s)")

        result = monte_carlo(case, seeds, engine, progress=progress)
        echo(f"{case.scenario}: {len(seeds)} seeds in {time.perf_counter() - start:.1f} s")
        results.append(result)
        for line in result.lines():
            echo(line)
        echo("")
    loop = None
    if loop_scenarios:
        by_name = {result.case.scenario: result for result in results}
        missing = [name for name in loop_scenarios if name not in by_name]
        if missing:
            raise ConfigurationError(f"The closed loop needs a Monte Carlo case of {missing}.")
        scenarios = [load_scenario(name) for name in loop_scenarios]
        if loop_duration is not None:
            scenarios = [dataclasses.replace(s, duration=loop_duration, windows=None) for s in scenarios]
        identified = {name: identified_robot(by_name[name]) for name in loop_scenarios}
        start = time.perf_counter()
        loop = compare_nominals(scenarios, identified, engine=engine)
        echo(f"closed loop: {len(loop.runs)} runs in {time.perf_counter() - start:.1f} s")
        for line in loop.lines():
            echo(line)
    return IdentificationStudy(tuple(results), loop)
