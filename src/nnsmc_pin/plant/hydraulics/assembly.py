"""The bench's parts built from its parameters: drives, actuator arrays, inner loop, seals.

:class:`~.plant.HydraulicPlant` builds its parts here once, at construction; each function
validates what it builds with the offending values and a fix.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.cylinder import HydraulicCylinder
from nnsmc_pin.model.params import ManipulatorParams
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.plant.hydraulics.actuator_arrays import ActuatorArrays
from nnsmc_pin.plant.hydraulics.capacity import TorqueCapacity
from nnsmc_pin.plant.hydraulics.cylinder_actuator import CylinderActuator
from nnsmc_pin.plant.hydraulics.inner_loop import InnerLoop
from nnsmc_pin.plant.hydraulics.parameters import ActuatorParameters, HydraulicParameters
from nnsmc_pin.plant.hydraulics.parts import Actuator, BenchParts
from nnsmc_pin.plant.hydraulics.rotary_actuator import RotaryActuator
from nnsmc_pin.plant.hydraulics.seal_friction import SealFrictionArrays
from nnsmc_pin.plant.hydraulics.servo_valve import ServoValve

Vector = NDArray[np.float64]


def check_one_per_joint(parameters: HydraulicParameters, robot: RobotModel) -> None:
    """Refuse parameters that do not give one actuator per joint of ``robot``.

    Raises:
        ConfigurationError: The counts, and the fix.
    """
    if len(parameters.actuators) != robot.nv:
        raise ConfigurationError(
            f"The hydraulic parameters {parameters.source!r} give {len(parameters.actuators)} "
            f"actuators but robot {robot.name!r} has {robot.nv} joints; give one "
            "[actuators.jointN] table per joint."
        )


def drives(
    parameters: HydraulicParameters,
    limits: tuple[Vector, Vector],
    cylinder: HydraulicCylinder | None = None,
) -> tuple[Actuator, ...]:
    """One actuator per joint, a cylinder or a rotary drive.

    The cylinder of geometry ``cylinder`` (Table 1's when None); a rotary drive over its joint's
    position ``limits`` [rad] (lower, upper).
    """
    cylinder = cylinder or HydraulicCylinder.from_params(ManipulatorParams())
    low, high = limits
    built: list[Actuator] = []
    for joint, actuator in enumerate(parameters.actuators):
        if actuator.kind == "cylinder":
            built.append(CylinderActuator(actuator, cylinder))
        else:
            built.append(RotaryActuator(actuator, (float(low[joint]), float(high[joint]))))
    return tuple(built)


def actuator_arrays(
    actuators: tuple[ActuatorParameters, ...], drives: tuple[Actuator, ...]
) -> ActuatorArrays:
    """The actuators' constants as arrays over the joints (:mod:`.actuator_arrays`)."""
    areas = np.array([a.areas for a in actuators])
    travel, stops = np.array([d.travel for d in drives]), np.array([d.stops for d in drives])
    return ActuatorArrays(
        area_a=areas[:, 0].copy(),
        area_b=areas[:, 1].copy(),
        dead_volume=np.array([a.dead_volume for a in actuators]),
        leakage=np.array([a.leakage for a in actuators]),
        travel_low=travel[:, 0].copy(),
        travel_high=travel[:, 1].copy(),
        stop_low=stops[:, 0].copy(),
        stop_high=stops[:, 1].copy(),
        stop_stiffness=np.array([a.stop_stiffness for a in actuators]),
        stop_damping=np.array([a.stop_damping for a in actuators]),
        cylinders=tuple(j for j, d in enumerate(drives) if isinstance(d, CylinderActuator)),
    )


def check_pushes_both_ways(parameters: HydraulicParameters, arrays: ActuatorArrays) -> None:
    """Refuse an actuator whose stall forces at the supply and tank pressures have one sign.

    Raises:
        ConfigurationError: Such an actuator, with its stall forces and the largest tank pressure.
    """
    fluid = parameters.fluid
    for joint, (a_a, a_b) in enumerate(zip(arrays.area_a, arrays.area_b, strict=True)):
        extend = a_a * fluid.supply_pressure - a_b * fluid.tank_pressure
        retract = a_b * fluid.supply_pressure - a_a * fluid.tank_pressure
        if not (extend > 0.0 and retract > 0.0):
            raise ConfigurationError(
                f"{parameters.source or 'The hydraulic parameters'}: joint {joint + 1}'s "
                f"actuator cannot push both ways at tank_pressure = {fluid.tank_pressure:g} Pa "
                f"and supply_pressure = {fluid.supply_pressure:g} Pa (stall forces {extend:g} "
                f"and {-retract:g}); lower the tank pressure below A_b / A_a = "
                f"{a_b / a_a:.3g} of the supply's."
            )


def inner_loop(parameters: HydraulicParameters, valve: ServoValve, arrays: ActuatorArrays) -> InnerLoop:
    """The torque-to-valve loop of the ``[inner_loop]`` table over the plant's own parts."""
    loop = parameters.inner_loop
    return InnerLoop(
        valve,
        loop.mode,
        2.0 * math.pi * loop.force_bandwidth,
        parameters.fluid,
        arrays,
        loop.flow_feedforward,
        loop.rate,
        loop.pressure_noise,
        loop.integral_time,
        loop.noise_seed,
    )


def seal_friction(actuators: tuple[ActuatorParameters, ...]) -> SealFrictionArrays:
    """The seals' friction coefficients over the joints (:mod:`.seal_friction`)."""
    return SealFrictionArrays(
        **{
            name: np.array([getattr(a, f"seal_{name}") for a in actuators])
            for name in SealFrictionArrays._fields
        }
    )


def torque_capacity(parts: BenchParts) -> TorqueCapacity:
    """The stall torques of the actuators (:mod:`.capacity`), from the plant's parts."""
    fluid, arrays = parts.parameters.fluid, parts.arrays
    cylinders = arrays.cylinders
    hinges = None
    if cylinders:
        c = parts.drives[cylinders[0]].cylinder  # type: ignore[union-attr]
        hinges = (c.d0, c.d1, c.d2, c.q3_max)
    return TorqueCapacity(
        fluid.supply_pressure,
        fluid.tank_pressure,
        arrays.area_a.copy(),
        arrays.area_b.copy(),
        cylinders[0] if cylinders else None,
        hinges,
    )


def describe(plant: Any) -> str:
    """A :class:`~.plant.HydraulicPlant`'s ``repr``: its robot, parameters' source and settings."""
    p = plant.parameters
    return (
        f"HydraulicPlant(robot={plant.robot.name!r}, parameters={p.source!r}, "
        f"supply_pressure={p.fluid.supply_pressure:g}, bulk_modulus={p.fluid.bulk_modulus:g}, "
        f"valve_frequency={p.valve.natural_frequency:g}, inner_loop={p.inner_loop.mode!r}, "
        f"force_bandwidth={p.inner_loop.force_bandwidth:g}, "
        f"air_fraction={p.fluid.air_fraction:g}, supply={p.supply.model!r}, "
        f"port_relief={p.port_valves.relief_flow > 0.0}, "
        f"check_valves={p.port_valves.check_flow > 0.0}, "
        f"kinds={[a.kind for a in p.actuators]}, payload_masses={plant.payload.masses.tolist()})"
    )
