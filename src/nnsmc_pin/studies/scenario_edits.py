"""A scenario with one thing changed, for the studies: the valves' bandwidth or a controller's gains."""

from __future__ import annotations

import dataclasses

from nnsmc_pin.scenario.scenario import Scenario


def with_valves(scenario: Scenario, valve_scale: float) -> Scenario:
    """``scenario`` with its servo valves' natural frequency times ``valve_scale``; no other change."""
    if valve_scale == 1.0:
        return scenario
    assert scenario.hydraulics is not None
    return dataclasses.replace(
        scenario, hydraulics=scenario.hydraulics.scaled(valve_bandwidth=valve_scale)
    )


def with_gains(scenario: Scenario, name: str, **gains: object) -> Scenario:
    """``scenario`` with ``gains`` added to its ``[controllers.NAME]`` table (constructor keywords)."""
    table = {**scenario.controllers.get(name, {}), **gains}
    return dataclasses.replace(scenario, controllers={**scenario.controllers, name: table})
