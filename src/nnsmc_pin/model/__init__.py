"""Model layer: the URDF, Pinocchio's dynamics terms, the cylinder and Appendix A."""

from nnsmc_pin.model.cylinder import HydraulicCylinder
from nnsmc_pin.model.params import ManipulatorParams
from nnsmc_pin.model.robot import PAPER_ROBOT, RobotModel, load_robot, manipulator
from nnsmc_pin.model.urdf import manipulator_urdf

__all__ = [
    "HydraulicCylinder",
    "ManipulatorParams",
    "PAPER_ROBOT",
    "RobotModel",
    "load_robot",
    "manipulator",
    "manipulator_urdf",
]
