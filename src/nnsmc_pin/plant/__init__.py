"""The true plant: the robot as it really is, and how its state moves forward.

The layer between the model and the controllers (STYLE.md: model -> plant -> controllers ->
simulation): :class:`Plant` (the URDF robot, its payload schedule, joint friction and actuator
limits, eq. 1), the hydraulic bench that drives the same arm through valves and cylinders
(:mod:`.hydraulics`), the encoder model the controllers read the state through
(:mod:`.measurement`), and the integrators that advance it (:mod:`.integrators`,
:mod:`.rosenbrock`). Nothing here knows a controller or an engine.
"""

from nnsmc_pin.plant.actuators import ActuatorLimits
from nnsmc_pin.plant.dormand_prince import DormandPrince45
from nnsmc_pin.plant.friction import JointFriction
from nnsmc_pin.plant.integrator_table import integrator_from_table
from nnsmc_pin.plant.integrators import FixedStepRK4, IntegrationStats, Integrator
from nnsmc_pin.plant.measurement import (
    PAPER_ENCODER_COUNTS,
    MeasurementModel,
    Sensor,
    measurement_from_table,
)
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.plant.plant import Plant
from nnsmc_pin.plant.rosenbrock import Rosenbrock2
from nnsmc_pin.plant.runge_kutta import integrate, rk4_step

__all__ = [
    "ActuatorLimits",
    "DormandPrince45",
    "FixedStepRK4",
    "IntegrationStats",
    "Integrator",
    "JointFriction",
    "MeasurementModel",
    "PAPER_ENCODER_COUNTS",
    "PayloadSchedule",
    "Plant",
    "Rosenbrock2",
    "Sensor",
    "integrate",
    "integrator_from_table",
    "measurement_from_table",
    "rk4_step",
]
