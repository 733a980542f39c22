"""nnsmc-pin: neural-network sliding mode control (Truong, Tran and Ahn, 2019) on Pinocchio."""

from nnsmc_pin.controllers.registry import CONTROLLERS, PAPER_CONTROLLERS, make_controller
from nnsmc_pin.exceptions import (
    ActuatorRangeError,
    ConfigurationError,
    EmptyWindowWarning,
    GeneratedDynamicsError,
    KernelUnsupported,
    ModelLoadError,
    ModelStructureError,
    NnsmcError,
    ReferenceDataError,
    ReferenceFileNotFoundError,
    ResultFileError,
    SimulationDivergedError,
    StateError,
    StepTooStiffError,
    UrdfNotFoundError,
)
from nnsmc_pin.metrics import metrics_rows
from nnsmc_pin.model import (
    PAPER_ROBOT,
    HydraulicCylinder,
    ManipulatorParams,
    RobotModel,
    load_robot,
    manipulator,
    manipulator_urdf,
)
from nnsmc_pin.plant import PayloadSchedule
from nnsmc_pin.scenario import Scenario, load_scenario
from nnsmc_pin.simulation import SimulationResult, simulate
from nnsmc_pin.studies import run_comparison, run_controller
from nnsmc_pin.trajectory import (
    ReferenceSample,
    SinusoidalReference,
    SplineReference,
    load_reference_table,
)
from nnsmc_pin.version import __version__

__all__ = [
    "ActuatorRangeError",
    "CONTROLLERS",
    "ConfigurationError",
    "EmptyWindowWarning",
    "GeneratedDynamicsError",
    "HydraulicCylinder",
    "KernelUnsupported",
    "ManipulatorParams",
    "ModelLoadError",
    "ModelStructureError",
    "NnsmcError",
    "PAPER_CONTROLLERS",
    "PAPER_ROBOT",
    "PayloadSchedule",
    "ReferenceDataError",
    "ReferenceFileNotFoundError",
    "ReferenceSample",
    "ResultFileError",
    "RobotModel",
    "Scenario",
    "SimulationDivergedError",
    "SimulationResult",
    "SinusoidalReference",
    "SplineReference",
    "StateError",
    "StepTooStiffError",
    "UrdfNotFoundError",
    "__version__",
    "load_reference_table",
    "load_robot",
    "load_scenario",
    "make_controller",
    "manipulator",
    "manipulator_urdf",
    "metrics_rows",
    "run_comparison",
    "run_controller",
    "simulate",
]
