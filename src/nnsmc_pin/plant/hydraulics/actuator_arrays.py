"""The bench's actuators as arrays over the joints: what the right-hand side and the kernel read.

:class:`~nnsmc_pin.plant.hydraulics.plant.HydraulicPlant` builds them once from its actuators'
parameters; the inner loop reads the same object, and so does the kernel (``ActuatorArrays`` of
``plant/hydraulics/hydraulic_plant_spec.hpp``, a kernel record).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


class ActuatorArrays(NamedTuple):
    """The actuators' constants over the joints, each shape (n,): what the right-hand side reads.

    Attributes:
        area_a: ``A_a`` [m^2 or m^3/rad].
        area_b: ``A_b`` [m^2 or m^3/rad].
        dead_volume: Each chamber's volume at its end of travel [m^3].
        leakage: Cross-port leakage coefficients ``C_l`` [m^3/(s Pa)].
        travel_low: Start of each actuator's travel [m or rad].
        travel_high: End of each actuator's travel [m or rad].
        stop_low: Lower end stops [m or rad].
        stop_high: Upper end stops [m or rad].
        stop_stiffness: End-stop stiffness [N/m or N m/rad].
        stop_damping: End-stop damping [N s/m or N m s/rad].
        cylinders: The joints driven by the cylinder; the others are rotary drives.
    """

    area_a: Vector
    area_b: Vector
    dead_volume: Vector
    leakage: Vector
    travel_low: Vector
    travel_high: Vector
    stop_low: Vector
    stop_high: Vector
    stop_stiffness: Vector
    stop_damping: Vector
    cylinders: tuple[int, ...]
