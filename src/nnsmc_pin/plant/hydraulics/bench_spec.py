"""The bench's records across the kernel boundary: what a run reads, and the state it ends with.

:class:`HydraulicSpec` is what the kernel's ``hydraulic_plant.hpp`` reads, from the started
plant (:func:`kernel_bench`); :class:`HydraulicState` is the state a kernel run ends with, which
``HydraulicPlant.restore_state`` takes by name, as a Python run leaves the plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.boundary import kernel_spec_of
from nnsmc_pin.exceptions import KernelUnsupported
from nnsmc_pin.plant.hydraulics.actuator_arrays import ActuatorArrays
from nnsmc_pin.plant.hydraulics.balances import ledger_size
from nnsmc_pin.plant.hydraulics.chamber import FluidSpec
from nnsmc_pin.plant.hydraulics.cylinder_actuator import CylinderActuator, CylinderSpec
from nnsmc_pin.plant.hydraulics.inner_loop import InnerLoop, InnerLoopSpec
from nnsmc_pin.plant.hydraulics.parameters import INNER_LOOP_MODES
from nnsmc_pin.plant.hydraulics.parts import BenchParts
from nnsmc_pin.plant.hydraulics.port_valves import PortValveSpec
from nnsmc_pin.plant.hydraulics.rotary_actuator import RotaryActuator
from nnsmc_pin.plant.hydraulics.seal_friction import SealFrictionArrays
from nnsmc_pin.plant.hydraulics.servo_valve import ServoValve, ValveSpec
from nnsmc_pin.plant.hydraulics.stepping import StepSpec, step_spec
from nnsmc_pin.plant.hydraulics.supply import SupplySpec

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class HydraulicSpec:
    """The kernel record of the bench (``plant/hydraulics/hydraulic_plant_spec.hpp``).

    What the right-hand side reads, and the state ``HydraulicPlant.start`` gave, shape (6 nv + 1,).
    """

    fluid: FluidSpec
    valve: ValveSpec
    inner_loop: InnerLoopSpec
    cylinder: CylinderSpec | None
    arrays: ActuatorArrays
    seal_friction: SealFrictionArrays
    ports: PortValveSpec
    supply: SupplySpec
    stepping: StepSpec
    initial_state: Vector


@dataclass(frozen=True)
class HydraulicState:
    """The bench's state at the end of a run, for ``restore_state`` (``hydraulic_plant_spec.hpp``).

    Attributes:
        state: The full state vector (:mod:`.parts`). Shape (6 n + 1,).
        ledger: The cumulative oil [m^3] and energy [J] of every element (:mod:`.balances`).
            Shape (13 n + 4,).
        command: The torque command the inner loops hold [N m]. Shape (n,).
        memory: The valves' play memory (``HydraulicPlant.spool_memory``). Shape (n,).
        loop_command: The sampled loop's held valve command [-]. Shape (n,).
        loop_integral: The sampled loop's PI integral. Shape (n,).
        sample: The sampled loop's sample count (:mod:`.sensor_noise` draws by it).
        step: The error-controlled step carried to the next period [s] (inf before the first).
    """

    state: Vector
    ledger: Vector
    command: Vector
    memory: Vector
    loop_command: Vector
    loop_integral: Vector
    sample: int
    step: float


def starting_state(state: Vector, command: Vector) -> HydraulicState:
    """The state a run starts from: ``state`` and the held ``command``, all else at zero.

    The ledger, the valves' play memory and the sampled loop at zero, no step carried.
    """
    command = np.asarray(command, dtype=float)
    zero = np.zeros(command.shape[0])
    return HydraulicState(
        state=state,
        ledger=np.zeros(ledger_size(command.shape[0])),
        command=command,
        memory=zero,
        loop_command=zero,
        loop_integral=zero,
        sample=0,
        step=math.inf,
    )


def kernel_bench(parts: BenchParts) -> HydraulicSpec:
    """What the kernel's ``plant/hydraulics/hydraulic_plant.hpp`` reads, from the started plant.

    The kernel takes one valve, one fluid, one set of actuator arrays and one cylinder
    geometry, as the plant builds them; parts replaced or rebuilt apart from the plant are
    Python code, or differ from what the kernel would be given.

    Raises:
        KernelUnsupported: Such a part.
    """
    loop = parts.inner_loop
    for part, builtin in ((parts.valve, ServoValve), (loop, InnerLoop)):
        if type(part) is not builtin:
            raise KernelUnsupported(
                f"the hydraulic plant's {type(part).__name__} is not the built-in {builtin.__name__}"
            )
    drives = parts.drives
    if any(type(drive) not in (RotaryActuator, CylinderActuator) for drive in drives):
        raise KernelUnsupported(
            "a hydraulic actuator is not a built-in RotaryActuator or CylinderActuator"
        )
    fluid, arrays = parts.parameters.fluid, parts.arrays
    cylinders = [drive for drive in drives if isinstance(drive, CylinderActuator)]
    consistent = (  # the inner loop reads the plant's own parts, and one cylinder geometry
        loop.mode in INNER_LOOP_MODES
        and loop.valve is parts.valve
        and loop.fluid is fluid
        and loop.arrays is arrays
        and len({drive.cylinder for drive in cylinders}) <= 1
    )
    if not consistent:
        raise KernelUnsupported(
            "the hydraulic plant's inner loop, valve or cylinders were changed apart from the "
            "plant; build a HydraulicPlant from changed HydraulicParameters instead"
        )
    oil = parts.oil
    return HydraulicSpec(
        fluid=FluidSpec(
            supply_pressure=fluid.supply_pressure,
            tank_pressure=fluid.tank_pressure,
            bulk_modulus=oil.bulk_modulus,
            air_fraction=oil.air_fraction,
            vapour_pressure=oil.vapour_pressure,
        ),
        valve=kernel_spec_of(parts.valve, "the hydraulic plant's"),
        inner_loop=kernel_spec_of(loop, "the hydraulic plant's"),
        cylinder=kernel_spec_of(cylinders[0], "the hydraulic plant's") if cylinders else None,
        arrays=arrays,
        seal_friction=parts.seal_friction,
        ports=parts.ports,
        supply=parts.supply,
        stepping=step_spec(parts),
        initial_state=parts.state,
    )
