"""A run resolved once: the validated specification that either engine executes.

:func:`resolve_run` turns a scenario and its overrides into a :class:`SimulationSpec` (plant,
controller, reference, timing, integrator, encoder model, divergence bounds, initial state). The
engines (:func:`~nnsmc_pin.simulation.simulator.run_python` and :mod:`.native`) execute it into a
:class:`RunLog`, and :func:`assemble_result` makes the :class:`SimulationResult` of either. The
run's mode and clock are resolved by :mod:`.run_timing`, and :mod:`.log_memory` refuses a run whose
logs would not fit in memory.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel, load_robot
from nnsmc_pin.plant.actuators import ActuatorLimits
from nnsmc_pin.plant.friction import JointFriction
from nnsmc_pin.plant.hydraulics.plant import HydraulicPlant
from nnsmc_pin.plant.integrator_table import integrator_from_table
from nnsmc_pin.plant.integrators import Integrator
from nnsmc_pin.plant.measurement import MeasurementModel, measurement_from_table
from nnsmc_pin.plant.plant import Plant
from nnsmc_pin.scenario.scenario import Scenario
from nnsmc_pin.simulation.generated_dynamics import DYNAMICS
from nnsmc_pin.simulation.log_memory import check_log_memory
from nnsmc_pin.simulation.run_metadata import controller_parameters, plant_metadata
from nnsmc_pin.simulation.run_timing import RunTiming, run_timing
from nnsmc_pin.trajectory import ReferenceSample, SplineReference, reference_table
from nnsmc_pin.validation import check_scalar, finite_array
from nnsmc_pin.work_bounds import MAX_PERIODS_PER_RUN, check_work

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class DivergenceLimits:
    """Bounds beyond which a run counts as diverged. Non-finite values always do.

    The defaults are far beyond any motion of the tracking tasks (reference speeds below 1 rad/s,
    torques below 100 N m for the paper's arm) yet tight enough to catch a transient numerical
    blow-up that recovers by itself: PD with gravity compensation in continuous mode with a
    fixed RK4 step of 1e-4 s spins joint 1 up to 665 rad/s and 6.6e3 N m near t = 9.7 s, then
    settles.

    Attributes:
        position: Largest admissible ``|q_i|`` [rad] (about 16 turns).
        velocity: Largest admissible ``|qdot_i|`` [rad/s] (about 950 rpm).
        torque: Largest admissible ``|tau_i|`` [N m].
    """

    position: float = 100.0
    velocity: float = 100.0
    torque: float = 1.0e4

    def __post_init__(self) -> None:
        for name, unit in (("position", "rad"), ("velocity", "rad/s"), ("torque", "N m")):
            check_scalar(
                getattr(self, name),
                f"DivergenceLimits.{name}",
                positive=True,
                finite=False,
                what="> 0",
                unit=unit,
                hint="math.inf switches the bound off.",
            )


def build_plant(scenario: Scenario, robot: RobotModel) -> Plant:
    """The true plant of a scenario: ``robot`` plus the scenario's payload, friction and actuators.

    A scenario with a ``[hydraulics]`` table gets a
    :class:`~nnsmc_pin.plant.hydraulics.plant.HydraulicPlant` in place of torque sources.

    Args:
        scenario: Provides the payload profile, the friction and the actuator limits.
        robot: The URDF model (without payload), e.g. from :func:`nnsmc_pin.load_robot`.

    Raises:
        ConfigurationError: The scenario's friction or limits do not have one entry per joint.
    """
    if scenario.viscous_friction.shape != (robot.nv,):
        raise ConfigurationError(
            f"Scenario {scenario.name!r} gives friction for {scenario.viscous_friction.shape[0]} "
            f"joints, but robot {robot.name!r} has {robot.nv}."
        )
    friction = JointFriction(viscous=scenario.viscous_friction, coulomb=scenario.coulomb_friction)
    if scenario.hydraulics is not None:
        return HydraulicPlant(robot, scenario.hydraulics, scenario.payload, friction)
    actuators = ActuatorLimits.of(robot, scenario.torque_limit, scenario.rate_limit)
    return Plant(robot, scenario.payload, friction, actuators)


@dataclass(frozen=True)
class SimulationSpec:
    """One run, resolved and validated: everything an engine needs and nothing else.

    Built by :func:`resolve_run` from a scenario and its overrides; executed into a
    :class:`SimulationResult` by :func:`execute` on the Python loop (:func:`run_python`) or the
    compiled kernel (:mod:`nnsmc_pin.simulation.native`).

    Attributes:
        scenario: Name of the scenario, for the result.
        plant: The true plant: models per payload level and friction.
        controller: The controller, in the state the run starts from.
        reference: The joint reference ``t -> ReferenceSample``.
        timing: Mode, control period, duration, logging and substeps.
        integrator: The continuous-mode integrator (None in sampled mode).
        measurement: The encoder model, or None when the controller reads the true state.
        limits: Divergence bounds.
        q0: Initial joint positions [rad]. Shape (nv,).
        v0: Initial joint velocities [rad/s]. Shape (nv,).
        adapt: Whether :meth:`Controller.update` runs (False freezes the weights).
        dynamics: The native engine's rigid-body terms: ``"generated"``, ``"pinocchio"``, or None
            for generated where it builds (:mod:`~nnsmc_pin.simulation.generated_dynamics`).
        metadata: JSON-ready facts of the scenario for the result (model error, payload, limits).
    """

    scenario: str
    plant: Plant
    controller: Controller
    reference: Callable[[float], ReferenceSample]
    timing: RunTiming
    integrator: Integrator | None
    measurement: MeasurementModel | None
    limits: DivergenceLimits
    q0: Vector
    v0: Vector
    adapt: bool = True
    dynamics: str | None = None
    metadata: dict[str, object] = field(default_factory=dict)

    @property
    def rows(self) -> int:
        """Logged samples of the run."""
        return (self.timing.steps + self.timing.every - 1) // self.timing.every

    def times(self) -> Vector:
        """The control instants ``k dt`` [s]. Shape (steps,)."""
        return np.arange(self.timing.steps, dtype=float) * self.timing.dt


def resolve_run(
    scenario: Scenario,
    controller: Controller,
    *,
    plant: Plant | None = None,
    mode: str | None = None,
    dt: float | None = None,
    duration: float | None = None,
    substeps: int | None = None,
    integrator: Integrator | None = None,
    log_period: float | None = None,
    measurement: MeasurementModel | bool | None = None,
    freeze_adaptation: bool = False,
    q0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    limits: DivergenceLimits | None = None,
    dynamics: str | None = None,
) -> SimulationSpec:
    """Resolve a scenario and its overrides once into a validated :class:`SimulationSpec`.

    Arguments are those of :func:`simulate`; arguments left at None take the scenario's value.

    Raises:
        ConfigurationError: Bad mode, period, duration, integrator, measurement, initial state,
            dynamics, or a controller built for another ``dt``; a hydraulic plant in continuous
            mode or with ``substeps`` other than 1 (it chooses its own).
    """
    timing = run_timing(scenario, mode, dt, duration, log_period, substeps)
    dynamics = scenario.dynamics if dynamics is None else dynamics
    if dynamics not in (None, *DYNAMICS):
        raise ConfigurationError(
            f"dynamics must be one of {list(DYNAMICS)} (or None: generated where it builds), got "
            f"{dynamics!r}."
        )
    if not math.isclose(controller.dt, timing.dt, rel_tol=1e-9):
        raise ConfigurationError(
            f"Controller {type(controller).__name__} was built with dt={controller.dt} s but the "
            f"simulation's control period is dt={timing.dt} s (mode {timing.mode!r}); build it "
            f"with dt={timing.dt}."
        )
    model = _measurement(scenario, measurement)
    if model is not None and timing.mode == "continuous":
        raise ConfigurationError(
            "The measurement model samples the encoders at the control period; use "
            "mode='sampled', or measurement=False for a continuous run."
        )
    if timing.mode == "continuous":
        if integrator is None:
            integrator = integrator_from_table(scenario.integrator or {})
        integrator.check_period(timing.dt)
    else:
        integrator = None
    plant = plant if plant is not None else build_plant(scenario, load_robot(scenario.robot))
    if plant.actuators.rate is not None and timing.mode == "continuous":
        raise ConfigurationError(
            "The actuators' rate limit applies per control period, in mode='sampled' only; drop "
            "rate_limit or simulate in the sampled mode."
        )
    if isinstance(plant, HydraulicPlant):
        if timing.mode != "sampled":
            raise ConfigurationError(
                "The hydraulic plant runs in mode='sampled' only (its inner loops hold the "
                "controller's samples); use mode='sampled'."
            )
        requested = scenario.substeps if substeps is None else substeps
        if requested != 1:
            raise ConfigurationError(
                f"substeps={requested!r} sets the torque-source plant's RK4 steps; the hydraulic "
                "bench chooses its own from its fastest eigenvalue. Set HydraulicParameters."
                "substeps (the [hydraulics] substeps key) to fix them."
            )
    if isinstance(scenario.reference, SplineReference):
        scenario.reference.check_covers(0.0, timing.duration)
    nv = plant.nv
    if scenario.reference.dof != nv:
        raise ConfigurationError(
            f"Scenario {scenario.name!r} has a {scenario.reference.dof}-joint reference but the "
            f"plant has {nv} joints."
        )
    q_start, v_start, _ = reference_table(scenario.reference, np.zeros(1))
    check_log_memory(timing, nv, controller, model is not None, isinstance(plant, HydraulicPlant))
    check_work(  # after the logs' check: a run too long to log is refused for its memory first
        timing.steps,
        MAX_PERIODS_PER_RUN,
        "control periods",
        f"duration = {timing.duration:g} s at dt = {timing.dt:g} s",
        "shorten the run or lengthen dt.",
    )
    return SimulationSpec(
        scenario=scenario.name,
        plant=plant,
        controller=controller,
        reference=scenario.reference,
        timing=timing,
        integrator=integrator,
        measurement=model,
        limits=limits or DivergenceLimits(),
        q0=q_start[0] if q0 is None else finite_array(q0, "q0", (nv,)).copy(),
        v0=v_start[0] if v0 is None else finite_array(v0, "v0", (nv,)).copy(),
        adapt=not freeze_adaptation,
        dynamics=dynamics,
        metadata={**plant_metadata(plant), "controller": controller_parameters(controller)},
    )


def _measurement(
    scenario: Scenario, measurement: MeasurementModel | bool | None
) -> MeasurementModel | None:
    if measurement is None:
        table = scenario.measurement
        return None if table is None else measurement_from_table(table)
    if measurement is False:
        return None
    if isinstance(measurement, MeasurementModel):
        return measurement
    raise ConfigurationError(
        f"measurement must be a MeasurementModel, False or None, got {measurement!r}."
    )
