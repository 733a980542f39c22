"""nnsmc-pin: neural-network sliding mode control (Truong, Tran and Ahn, 2019) on Pinocchio."""

from nnsmc_pin.exceptions import (
    ActuatorRangeError,
    ConfigurationError,
    ModelLoadError,
    ModelStructureError,
    NnsmcError,
    SimulationDivergedError,
    StateError,
    UrdfNotFoundError,
)
from nnsmc_pin.model import (
    PAPER_ROBOT,
    HydraulicCylinder,
    ManipulatorParams,
    RobotModel,
    load_robot,
    manipulator,
    manipulator_urdf,
)
from nnsmc_pin.simulation.scenario import PayloadSchedule, Scenario, load_scenario
from nnsmc_pin.trajectory import ReferenceSample, SinusoidalReference

__version__ = "0.1.0"

__all__ = [
    "ActuatorRangeError",
    "ConfigurationError",
    "HydraulicCylinder",
    "ManipulatorParams",
    "ModelLoadError",
    "ModelStructureError",
    "NnsmcError",
    "PAPER_ROBOT",
    "PayloadSchedule",
    "ReferenceSample",
    "RobotModel",
    "Scenario",
    "SimulationDivergedError",
    "SinusoidalReference",
    "StateError",
    "UrdfNotFoundError",
    "__version__",
    "load_robot",
    "load_scenario",
    "manipulator",
    "manipulator_urdf",
]
