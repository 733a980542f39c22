"""The size of a run's logs, estimated before it runs, and the refusal of a run they would not fit."""

from __future__ import annotations

import numpy as np

from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.exceptions import LogSizeError
from nnsmc_pin.machine import physical_memory
from nnsmc_pin.plant.hydraulics.plant import SIGNALS
from nnsmc_pin.simulation.run_timing import RunTiming

BYTES_PER_VALUE = 8
"""Logged values are float64."""


def log_bytes(
    timing: RunTiming, nv: int, controller: Controller, measured: bool, hydraulic: bool
) -> int:
    """Estimated size of a run's logs and of its result [bytes], before it runs.

    Per logged sample: ``q, v, tau, tau_cmd, q_ref, v_ref`` (and ``q_measured, v_measured``) of
    ``nv`` joints, the controller's adapted weights, the hydraulic plant's signals, and ``t`` and
    the payload mass, each a float64.
    """
    rows = (timing.steps + timing.every - 1) // timing.every
    per_joint = 6 + (2 if measured else 0) + (len(SIGNALS) if hydraulic else 0)
    weights = sum(int(np.size(value)) for value in controller.adapted_gains().values())
    return rows * (per_joint * nv + weights + 2) * BYTES_PER_VALUE


def check_log_memory(
    timing: RunTiming, nv: int, controller: Controller, measured: bool, hydraulic: bool
) -> None:
    """Refuse a run whose logs would not fit in this machine's memory, for either engine.

    The command line checks the same before it simulates (``nnsmc_pin.outputs``), with the disk;
    this check is the Python API's, so that ``simulate(duration=1e7)`` is refused at once instead
    of ending in a failed allocation (the kernel) or hours of swapping (the Python loop).

    Raises:
        LogSizeError: The estimate (:func:`log_bytes`) exceeds the physical memory.
    """
    estimate = log_bytes(timing, nv, controller, measured, hydraulic)
    memory = physical_memory()
    if memory is None or estimate <= memory:
        return
    rows = (timing.steps + timing.every - 1) // timing.every
    raise LogSizeError(
        f"The logs of a {timing.duration:g} s run of {nv} joints, logged every "
        f"{timing.every * timing.dt:g} s ({rows:,} samples), would take about "
        f"{estimate / 2**30:,.0f} GiB, more than this machine's {memory / 2**30:,.1f} GiB of "
        "memory: shorten duration, or log less often (log_period, a multiple of dt).",
        estimate,
        memory,
    )
