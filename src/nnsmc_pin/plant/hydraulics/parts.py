"""What the bench's concepts read of the plant: its parts, and the geometry of its state.

:class:`BenchParts` is the plant as the rates (:mod:`.rates`), the stepping (:mod:`.stepping`), the
sampled loop (:mod:`.sampled_loop`), the linear analysis (:mod:`.linear_analysis`) and the signals
(:mod:`.signals`) see it: each takes the plant as an argument of this type, and none imports
:mod:`.plant`, which imports them all (no import circle). The functions here are the state's
geometry: its blocks, the actuators' kinematics, the chambers' volumes and pressures.

State vector, shape (6 n + 1,) for n joints, in this order::

    x = (q [rad], v [rad/s], c_a [m^3], c_b [m^3], x_v [-], x_v' [1/s], p_s [Pa])
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from nnsmc_pin.plant.friction import JointFriction
from nnsmc_pin.plant.hydraulics import supply
from nnsmc_pin.plant.hydraulics.actuator_arrays import ActuatorArrays
from nnsmc_pin.plant.hydraulics.chamber import Oil
from nnsmc_pin.plant.hydraulics.cylinder_actuator import CylinderActuator
from nnsmc_pin.plant.hydraulics.inner_loop import InnerLoop, actuator_force
from nnsmc_pin.plant.hydraulics.parameters import HydraulicParameters
from nnsmc_pin.plant.hydraulics.port_valves import PortValveSpec
from nnsmc_pin.plant.hydraulics.rotary_actuator import RotaryActuator
from nnsmc_pin.plant.hydraulics.seal_friction import SealFrictionArrays
from nnsmc_pin.plant.hydraulics.servo_valve import ServoValve
from nnsmc_pin.plant.hydraulics.supply import SupplySpec

Vector = NDArray[np.float64]

Actuator = RotaryActuator | CylinderActuator


class BenchParts(Protocol):
    """The plant's parts and state as its concepts read them (:class:`.plant.HydraulicPlant`)."""

    parameters: HydraulicParameters
    drives: tuple[Actuator, ...]
    arrays: ActuatorArrays
    valve: ServoValve
    inner_loop: InnerLoop
    seal_friction: SealFrictionArrays
    oil: Oil
    ports: PortValveSpec
    supply: SupplySpec
    state: Vector
    ledger: Vector
    tau_ref: Vector
    spool_memory: Vector
    loop_command: Vector
    loop_integral: Vector
    _sample: int
    safe: bool
    kink_window: float
    step_rtol: float
    step_atol: tuple[float, ...]
    friction: JointFriction

    @property
    def nv(self) -> int:
        """Joints."""

    @property
    def model(self) -> pin.Model:
        """The true arm's model (payload loaded)."""

    @property
    def _data(self) -> pin.Data: ...

    @property
    def loop_rate(self) -> float:
        """The torque loop's sampling rate [Hz]; 0 for a continuous one."""

    def accel(self, q: Vector, v: Vector, tau: Vector, sign: Vector | None = None) -> Vector:
        """The arm's joint accelerations [rad/s^2] under the delivered torque ``tau`` [N m]."""


def split(n: int, x: Vector) -> tuple[Vector, Vector, Vector, Vector, Vector, Vector, Vector]:
    """``(q, v, c_a, c_b, x_v, x_v', p_s)`` views of a state vector of n joints (``p_s`` shape (1,))."""
    return (
        x[:n],
        x[n : 2 * n],
        x[2 * n : 3 * n],
        x[3 * n : 4 * n],
        x[4 * n : 5 * n],
        x[5 * n : 6 * n],
        x[6 * n :],
    )


def kinematics(parts: BenchParts, q: Vector) -> tuple[Vector, Vector]:
    """``(y, J)`` of every actuator at joint positions ``q``, eq. (3)-(4) and (6)."""
    y = np.array(q, dtype=float)
    jacobian = np.ones(parts.nv)
    for joint in parts.arrays.cylinders:
        y[joint], jacobian[joint] = parts.drives[joint].kinematics(float(q[joint]))
    return y, jacobian


def volumes(arrays: ActuatorArrays, y: Vector) -> tuple[Vector, Vector]:
    """Chamber volumes ``(V_a, V_b)`` [m^3] at actuator positions ``y``.

    Floored at half the dead volume: only a run deep inside a stop gets there.
    """
    dead = arrays.dead_volume
    volume_a = np.maximum(dead + arrays.area_a * (y - arrays.travel_low), 0.5 * dead)
    volume_b = np.maximum(dead + arrays.area_b * (arrays.travel_high - y), 0.5 * dead)
    return volume_a, volume_b


def pressures_in(
    oil: Oil, n: int, x: Vector, volume_a: Vector, volume_b: Vector
) -> tuple[Vector, Vector]:
    """``(p_a, p_b)`` [Pa] of the contents of ``x`` in the chambers' volumes (:mod:`.chamber`)."""
    return (
        oil.pressure(volume_a / x[2 * n : 3 * n]),
        oil.pressure(volume_b / x[3 * n : 4 * n]),
    )


def holding_pressures(parts: BenchParts, q: Vector, torque: Vector) -> tuple[Vector, Vector]:
    """Chamber pressures [Pa] that deliver ``torque`` [N m] at ``q``, around mid pressure."""
    _, jacobian = kinematics(parts, q)
    fluid = parts.parameters.fluid
    mid = 0.5 * (fluid.supply_pressure + fluid.tank_pressure)
    force = actuator_force(np.asarray(torque, dtype=float), jacobian)
    a_a, a_b = parts.arrays.area_a, parts.arrays.area_b
    shift = (force - mid * (a_a - a_b)) / (a_a + a_b)
    low, high = fluid.tank_pressure, fluid.supply_pressure
    return np.clip(mid + shift, low, high), np.clip(mid - shift, low, high)


def with_pressures(parts: BenchParts, x: Vector, p_a: Vector, p_b: Vector) -> Vector:
    """A copy of state ``x`` whose chambers hold gauge pressures ``p_a, p_b`` [Pa] (contents set)."""
    x = np.array(x, dtype=float)
    n = parts.nv
    y, _ = kinematics(parts, x[:n])
    volume_a, volume_b = volumes(parts.arrays, y)
    oil = parts.oil
    x[2 * n : 3 * n] = volume_a / oil.specific_volume(np.asarray(p_a, dtype=float))
    x[3 * n : 4 * n] = volume_b / oil.specific_volume(np.asarray(p_b, dtype=float))
    return x


def start_state(parts: BenchParts, q: Vector, v: Vector, torque: Vector) -> Vector:
    """The state at ``(q, v)`` with the chambers holding ``torque`` [N m], the spools centred.

    The supply at :func:`~nnsmc_pin.plant.hydraulics.supply.start_pressure`.
    """
    p_a, p_b = holding_pressures(parts, q, torque)
    n = parts.nv
    start = np.concatenate(
        (q, v, np.ones(2 * n), np.zeros(2 * n), [supply.start_pressure(parts.supply)])
    )
    return with_pressures(parts, start, p_a, p_b)
