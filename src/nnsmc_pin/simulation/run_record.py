"""The kernel record of one run (``simulation/simulator_spec.hpp``'s ``RunSpec``), from its parts.

Each built-in part returns its own record from ``kernel_spec()`` (:mod:`nnsmc_pin.boundary`);
:func:`kernel_run` gathers them with the drive (a closed set: continuous, sampled on torque
sources, or the hydraulic bench), the timing and the rigid-body terms into a :class:`RunSpec`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.boundary import kernel_spec_of, to_kernel
from nnsmc_pin.exceptions import ConfigurationError, KernelUnsupported
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.plant.dormand_prince import DormandPrinceSpec
from nnsmc_pin.plant.hydraulics.plant import HydraulicPlant, HydraulicSpec
from nnsmc_pin.plant.integrators import RK4Spec
from nnsmc_pin.plant.measurement import MeasurementSpec
from nnsmc_pin.plant.plant import PlantSpec
from nnsmc_pin.plant.rosenbrock import Rosenbrock2Spec
from nnsmc_pin.simulation.compiled_kernel import _core
from nnsmc_pin.simulation.generated_dynamics import RigidBodyTerms
from nnsmc_pin.simulation.kernel_models import run_dynamics
from nnsmc_pin.simulation.resolved_run import SimulationSpec

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class ControllerSpec:
    """The kernel record of the controller (``controllers/registry.hpp``).

    The nominal model and the record of the law, one of the closed set ``ControllerLaw``.
    """

    nominal: RobotModel
    law: Any


@dataclass(frozen=True)
class ContinuousDrive:
    """The continuous mode's drive (``simulator_spec.hpp``): the law inside the integrator."""

    integrator: DormandPrinceSpec | RK4Spec | Rosenbrock2Spec


@dataclass(frozen=True)
class SampledTorqueDrive:
    """The sampled mode on torque sources (``simulator_spec.hpp``): RK4 steps per control period."""

    substeps: int


@dataclass(frozen=True)
class HydraulicDrive:
    """The sampled mode on the hydraulic bench (``simulator_spec.hpp``), its fixed RK4 substeps or 1."""

    bench: HydraulicSpec
    substeps: int


@dataclass(frozen=True)
class RunSpec:
    """The kernel record of one run (``simulator_spec.hpp``): every part's record, and the timing.

    ``drive`` is one of the closed set of drives; ``dynamics`` the rigid-body terms every model of
    the run evaluates by (the kernel checks that its models do).
    """

    plant: PlantSpec
    controller: ControllerSpec
    reference: Any
    q0: Vector
    v0: Vector
    drive: ContinuousDrive | SampledTorqueDrive | HydraulicDrive
    dt: float
    steps: int
    every: int
    measurement: MeasurementSpec | None
    position_limit: float
    velocity_limit: float
    torque_limit: float
    adapt: bool
    dynamics: RigidBodyTerms


def kernel_run(spec: SimulationSpec) -> RunSpec:
    """The kernel record of ``spec``: each part's own record, the drive, the timing and the dynamics.

    In the sampled mode the plant is started here, as :func:`~.python_engine.run_python` starts it,
    so the kernel gets the start state and the substeps the Python side computes (the one rule).
    The dynamics (:func:`run_dynamics`) are decided last, once every part has its record.

    Raises:
        KernelUnsupported: A part without a kernel twin (:func:`~nnsmc_pin.boundary.kernel_spec_of`).
        GeneratedDynamicsError: ``dynamics="generated"`` and a model's library does not build.
    """
    timing, plant, controller = spec.timing, spec.plant, spec.controller
    plant_spec = kernel_spec_of(plant, "the plant's", timing.dt, timing.steps)
    drive: ContinuousDrive | SampledTorqueDrive | HydraulicDrive
    if timing.mode == "sampled":
        plant.load_payload(float(plant_spec.changes.masses[0]))
        plant.start(spec.q0, spec.v0)
        substeps = plant.substeps_for(timing.dt, timing.substeps)
        if isinstance(plant, HydraulicPlant):
            drive = HydraulicDrive(bench=plant.kernel_bench(), substeps=substeps)
        else:
            drive = SampledTorqueDrive(substeps=substeps)
    else:  # the drives are a closed set: no kernel run holds the bench and an integrator
        if isinstance(plant, HydraulicPlant) or spec.integrator is None:
            raise KernelUnsupported("a continuous run needs an integrator and torque sources")
        drive = ContinuousDrive(integrator=kernel_spec_of(spec.integrator, "integrator"))
    law = kernel_spec_of(controller, "controller", builtin="a built-in controller")
    reference = kernel_spec_of(spec.reference, "reference", builtin="built in")
    measurement = (
        None
        if spec.measurement is None
        else kernel_spec_of(spec.measurement, "measurement model", timing.dt, timing.steps, plant.nv)
    )
    return RunSpec(
        plant=plant_spec,
        controller=ControllerSpec(nominal=controller.robot, law=law),
        reference=reference,
        q0=spec.q0,
        v0=spec.v0,
        drive=drive,
        dt=timing.dt,
        steps=timing.steps,
        every=timing.every,
        measurement=measurement,
        position_limit=spec.limits.position,
        velocity_limit=spec.limits.velocity,
        torque_limit=spec.limits.torque,
        adapt=spec.adapt,
        dynamics=RigidBodyTerms(run_dynamics(spec)),
    )


def native_reference(reference: object) -> Any:
    """The kernel's struct of a built-in reference, with the Python side's floats.

    Raises:
        ConfigurationError: ``reference`` has no kernel twin.
    """
    try:
        return to_kernel(kernel_spec_of(reference, "reference", builtin="built in"), _core)
    except KernelUnsupported as e:
        raise ConfigurationError(
            f"The native engine cannot sample a {type(reference).__name__}: {e}."
        ) from e
