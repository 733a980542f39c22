"""The JSON-ready facts of a run that its result records.

The controller's parameters, and the plant's payload and hydraulic bench.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.plant.hydraulics.plant import HydraulicPlant
from nnsmc_pin.plant.plant import Plant

Vector = NDArray[np.float64]


def controller_parameters(controller: Controller) -> dict[str, object]:
    """Every gain of ``controller`` as JSON-ready values, taken before the run.

    Its ``repr`` and its public numeric attributes, those of its parts (adaptation law, weight
    box, sensitivity, initial weights) included; non-finite values become None.
    """
    return {"repr": repr(controller), "class": type(controller).__name__, **_numbers(controller)}


def _numbers(part: object, depth: int = 0) -> dict[str, object]:
    found: dict[str, object] = {}
    for name, value in vars(part).items():
        if name.startswith("_") or isinstance(value, RobotModel):
            continue
        if isinstance(value, (bool, int, float, str)):
            found[name] = value if not isinstance(value, float) or math.isfinite(value) else None
        elif isinstance(value, np.ndarray) and value.dtype.kind == "f" and value.size <= 10_000:
            found[name] = _finite(value.tolist())
        elif depth < 2 and hasattr(value, "__dict__") and type(value).__module__.startswith("nnsmc_pin"):
            found[name] = _numbers(value, depth + 1)
    return found


def _finite(values: object) -> object:
    """Nested lists of floats with the non-finite ones as None (JSON has no inf)."""
    if isinstance(values, list):
        return [_finite(value) for value in values]
    return values if not isinstance(values, float) or math.isfinite(values) else None


def plant_metadata(plant: Plant) -> dict[str, object]:
    """The plant's facts: its payload schedule, its actuator limits and, on the bench, the bench.

    The bench's are its ``repr`` and its actuators' ``torque_capacity``
    (:meth:`~nnsmc_pin.plant.hydraulics.capacity.TorqueCapacity.as_metadata`).
    """
    payload = plant.payload
    extra: dict[str, object] = {}
    if isinstance(plant, HydraulicPlant):
        extra["hydraulics"] = repr(plant)
        extra["torque_capacity"] = plant.torque_capacity().as_metadata()
    return {
        **extra,
        "payload": {
            "times": payload.times.tolist(),
            "masses": payload.masses.tolist(),
            "interpolation": payload.interpolation,
            "offset": payload.offset.tolist(),
            "frame": payload.frame or plant.robot.ee_frame,
            "inertia": None if payload.inertia is None else payload.inertia.tolist(),
        },
        "actuators": {
            "torque_limit": [float(x) if np.isfinite(x) else None for x in plant.actuators.torque],
            "rate_limit": None if plant.actuators.rate is None else plant.actuators.rate.tolist(),
        },
    }
