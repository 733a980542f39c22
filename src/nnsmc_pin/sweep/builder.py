"""Building a sweep in code, :func:`make_sweep`, and the axes that reproduce its base scenario."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.sweep.axes import HYDRAULIC_AXES, check_axis
from nnsmc_pin.sweep.controller_entry import ControllerEntry
from nnsmc_pin.sweep.definition import SweepSpec
from nnsmc_pin.validation import check_scalar


def base_axes(scenario: Scenario) -> dict[str, tuple[float, ...]]:
    """Axis values that reproduce the base scenario: its payload step, no model error, no noise."""
    step = scenario.payload.step_time
    return {
        "payload_mass": (float(scenario.payload.masses.max()),),
        "payload_step_time": (0.0 if step is None else step,),
        "mass_scale": (1.0,),
        "length_scale": (1.0,),
        "friction_scale": (1.0,),
        "position_noise": (0.0,),
        **{axis: (1.0,) for axis in HYDRAULIC_AXES},
    }


def make_sweep(
    scenario: Scenario | str,
    controllers: Sequence[str | ControllerEntry],
    *,
    duration: float | None = None,
    grid: dict[str, list[float] | tuple[float, ...]] | None = None,
    name: str = "sweep",
    repeats: int = 1,
    seed: int = 0,
    measurement: dict[str, Any] | None = None,
) -> SweepSpec:
    """Build a sweep in code; axes left out of ``grid`` keep the scenario's values.

    Args:
        scenario: Base scenario, or its name or path.
        controllers: Registry names (with the scenario's gains) or :class:`ControllerEntry` objects.
        duration: Simulated time of each run [s]; the scenario's by default.
        grid: Values per axis of :data:`AXES`.
        name: Sweep name.
        repeats: Noise realizations per grid point.
        seed: Master seed.
        measurement: Base encoder options, see :class:`SweepSpec`.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    entries = tuple(
        entry
        if isinstance(entry, ControllerEntry)
        else ControllerEntry.make(entry, entry, scenario.controllers.get(entry, {}))
        for entry in controllers
    )
    axes = base_axes(scenario)
    for axis, values in (grid or {}).items():
        axes[axis] = check_axis(axis, values)  # float() would take True for 1.0
    return SweepSpec(
        name=name,
        description="",
        scenario=scenario,
        duration=check_scalar(
            scenario.duration if duration is None else duration, "duration", positive=True, unit="s"
        ),
        controllers=entries,
        grid=axes,
        repeats=repeats,
        seed=seed,
        measurement=measurement,
    )
