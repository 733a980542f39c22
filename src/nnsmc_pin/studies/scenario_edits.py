"""A scenario with one thing changed, for the studies: valves, gains, or every element of the bench."""

from __future__ import annotations

import dataclasses
from typing import Any

from nnsmc_pin.plant.hydraulics.parameters import HydraulicParameters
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


def every_element_on(hydraulics: HydraulicParameters) -> HydraulicParameters:
    """``hydraulics`` with every optional element of issue 17 switched on, the substeps chosen.

    Valve underlap, slew limit and hysteresis, the valve mode's flow feed-forward, and seal
    friction on every actuator (joint 3's in N and m/s, the vanes' in N m and rad/s).
    """
    valve = dataclasses.replace(hydraulics.valve, underlap=0.01, slew_limit=100.0, hysteresis=0.03)
    loop = dataclasses.replace(hydraulics.inner_loop, flow_feedforward=True)
    seals: tuple[dict[str, Any], ...] = (
        {"seal_coulomb": 0.3, "seal_breakaway": 0.5, "seal_pressure_coefficient": 1e-8},
        {"seal_coulomb": 1.0, "seal_breakaway": 1.5, "seal_pressure_coefficient": 1e-8},
        {"seal_coulomb": 50.0, "seal_breakaway": 80.0, "seal_pressure_coefficient": 2e-6},
    )
    actuators = tuple(
        dataclasses.replace(
            actuator, **seal, seal_viscous=0.1 if joint < 2 else 200.0, seal_smoothing_velocity=0.01
        )
        for joint, (actuator, seal) in enumerate(zip(hydraulics.actuators, seals, strict=True))
    )
    return dataclasses.replace(
        hydraulics, valve=valve, inner_loop=loop, actuators=actuators, substeps=None
    )
