"""What the actuators could deliver, and how often the controller asked for more."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.metrics.signals import joint_columns
from nnsmc_pin.plant.hydraulics.capacity import TorqueCapacity
from nnsmc_pin.simulation.result import SimulationResult

Array = NDArray[np.float64]


def torque_capacity(result: SimulationResult) -> tuple[Array, Array]:
    """``(lowest, highest)`` torque [N m] the actuators could deliver at each sample. (T, n) each.

    On the hydraulic bench the stall torques at the logged ``q``
    (:class:`~nnsmc_pin.plant.hydraulics.capacity.TorqueCapacity`, from the run's metadata; NaN
    for a saved bench run that predates it); with torque sources ``-+ torque_limit`` (infinite
    without limits).
    """
    shape = result.tau_cmd.shape
    fields = result.metadata.get("torque_capacity")
    if fields is not None:
        return TorqueCapacity.from_metadata(fields).bounds(result.q)
    if "valve_saturated" in result.signals:
        return np.full(shape, np.nan), np.full(shape, np.nan)
    limit = np.inf if result.torque_limit is None else np.asarray(result.torque_limit, dtype=float)
    high = np.broadcast_to(limit, shape).astype(float)
    return -high, high


def over_capacity(tau_cmd: ArrayLike, lowest: ArrayLike, highest: ArrayLike) -> Array:
    """Fraction of the samples whose command lies outside ``[lowest, highest]`` [N m]. Shape (n,).

    NaN where the capacity is unknown (NaN). The commanded torque, not the delivered one: what the
    controller asked for that no actuator state could give.
    """
    command = joint_columns(tau_cmd)
    low, high = joint_columns(lowest), joint_columns(highest)
    outside = np.mean((command < low) | (command > high), axis=0)
    return np.where(np.isnan(low).any(axis=0), np.nan, outside)
