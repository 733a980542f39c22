"""A scenario's ``[hydraulics]`` table read into the bench's parameters, checked against the run.

The bench runs in the sampled mode only, with one actuator per joint, and sets its own steps: a
table that the bench would need more steps for than it may take is refused here, with the key
that was set and its line, before anything runs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from nnsmc_pin.exceptions import NnsmcError, SchemaError, StepTooStiffError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.plant.hydraulics.linear_analysis import substeps_reason
from nnsmc_pin.plant.hydraulics.parameter_file import overridden, scenario_parameters
from nnsmc_pin.plant.hydraulics.parameters import HydraulicParameters
from nnsmc_pin.plant.hydraulics.plant import HydraulicPlant
from nnsmc_pin.plant.hydraulics.stepping import MAX_STEPS, SUBSTEPS_FIX
from nnsmc_pin.scenario.reference import Reference
from nnsmc_pin.schema import Source
from nnsmc_pin.trajectory import reference_table

BENCH_UNREAD_ACTUATOR_KEYS = ("torque_limit", "rate_limit")
"""The ``[actuators]`` keys of the torque sources, which the hydraulic bench does not read."""


def bench_parameters(
    values: dict[str, Any],
    data: dict[str, Any],
    robot: RobotModel,
    reference: Reference,
    dt: float,
    path: Path,
    source: Source,
) -> HydraulicParameters | None:
    """The bench's parameters of a scenario's ``[hydraulics]`` table; None without the table.

    Args:
        values: The scenario, validated against its schema.
        data: The scenario as parsed, to tell the keys that were set.
        robot: The scenario's robot.
        reference: The scenario's reference; the bench's steps are probed at its start.
        dt: Control period [s].
        path: The scenario file, whose folder a relative parameter file is taken from.
        source: Where the scenario was read, for the errors.

    Raises:
        SchemaError: The bench in the continuous mode, with ``substeps`` at the top level or an
            ``[actuators]`` key (which only the torque sources read), with a parameter file it
            cannot read, with another number of actuators than joints, or
            needing more steps than it may take.
    """
    if values["hydraulics"] is None:
        return None
    n = robot.nv
    if values["mode"] != "sampled":
        raise source.error(("hydraulics",), None, "the hydraulic plant runs in mode = 'sampled' only.")
    if "substeps" in data:
        raise source.error(
            (),
            "substeps",
            "sets the torque sources' RK4 steps; the hydraulic bench sets its own "
            "(use substeps in [hydraulics]).",
        )
    for key in BENCH_UNREAD_ACTUATOR_KEYS:
        if key in data.get("actuators", {}):
            raise source.error(
                ("actuators",),
                key,
                "is read by the torque sources only, and this scenario's plant is the hydraulic "
                "bench ([hydraulics]), whose torque is what its valves and chamber pressures give: "
                "remove it (the bench's limits are its valve and supply parameters), or remove "
                "[hydraulics] to run on torque sources.",
            )
    try:
        hydraulics = scenario_parameters(values["hydraulics"], path)
    except SchemaError:
        raise
    except NnsmcError as e:
        raise source.error(("hydraulics",), "parameters", str(e)) from e
    if len(hydraulics.actuators) != n:
        raise source.error(
            ("hydraulics",),
            "parameters",
            f"gives {len(hydraulics.actuators)} actuators for the {n} joints of {robot.name!r}.",
        )
    if hydraulics.substeps is not None and hydraulics.substeps > MAX_STEPS:
        set_here = values["hydraulics"]["substeps"] is not None
        periods = values["duration"] / dt
        raise source.error(
            ("hydraulics",),
            "substeps" if set_here else "parameters",
            f"{'' if set_here else 'its file sets '}substeps = {hydraulics.substeps} RK4 steps per "
            f"{dt:g} s control period: {hydraulics.substeps * periods:.3g} steps over the "
            f"{values['duration']:g} s run, more than the {MAX_STEPS} per period the bench may take "
            f"({MAX_STEPS * periods:.3g} in this run). Give at most {MAX_STEPS}, or leave substeps "
            "out for the error-controlled steps.",
        )
    _check_substeps(hydraulics, robot, reference, dt, values["hydraulics"], source)
    return hydraulics


def _check_substeps(
    hydraulics: HydraulicParameters,
    robot: RobotModel,
    reference: Reference,
    dt: float,
    values: dict[str, Any],
    source: Source,
) -> None:
    """Refuse a bench whose steps, probed at the reference's start, exceed the maximum.

    The run probes again from its own start (:meth:`HydraulicPlant.substeps_for`); this
    check names the ``[hydraulics]`` key that was set, with the file's line, before anything runs.
    """
    if hydraulics.substeps is not None:
        return
    overrides = overridden(values)
    plant = HydraulicPlant(robot, hydraulics)
    q_start, v_start, _ = reference_table(reference, np.zeros(1))
    plant.start(q_start[0], v_start[0])
    try:
        plant.substeps_for(dt, 1)
    except StepTooStiffError as e:
        set_here = ", ".join(f"{key} = {_number_or_text(values[key])}" for key in overrides)
        what = f"{set_here} makes the bench" if overrides else "the parameter file's bench"
        raise source.error(
            ("hydraulics",),
            overrides[0] if overrides else "parameters",
            f"{what} need {e.substeps} steps per {dt:g} s control period "
            f"({substeps_reason(e.fastest)}), more than the {e.maximum} it may take. "
            f"{SUBSTEPS_FIX}",
        ) from e


def _number_or_text(value: Any) -> str:
    return repr(value) if isinstance(value, str) else f"{value:g}"
