"""The identification study's runs: its configuration, its excitation, and the noise of each seed.

Issue 27 §2 (:mod:`.identification_study` scores them). One excitation per case, designed within
the robot's travel (and, on the bench, inside the actuators' end stops) for the base regressor's
conditioning, is run in closed loop by the scenario's loop (its plant, friction, sampled SMC at
1 kHz, no payload) once per seed. A seed draws the measurement noise of its run: the encoders'
(quantization and white position noise, read by the controller and logged), and either the logged
joint torque's (the arm) or the chamber pressure sensors' (the bench), added to the log after the
run (:func:`noisy_result`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError
from nnsmc_pin.identification import (
    ESTIMATORS,
    ExcitationDesign,
    ExcitationLimits,
    closed_loop_check,
    design_excitation,
    sampled_gain,
)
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
            (:func:`~nnsmc_pin.identification.prepare`).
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
    :func:`~nnsmc_pin.identification.closed_loop_check`), and its sampled-loop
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
