"""What the real-time step's test modules share: the laws, the twins' builder, the states fed.

Every registered law, on paper-exp's nominal model and reference (sampled, dt = 1 ms). The
states the steps are fed are the reference's plus a tracking error (no plant) unless a test drives
the plant.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.realtime import (
    CompiledStep,
    ControllerStep,
    InputGuards,
    controller_state,
    scenario_step,
    step_spec,
)

NAMES = list(CONTROLLERS)
ADAPTING = [
    name for name in NAMES if controller_state(scenario_step("paper-exp", name).controller) is not None
]
DT = 1e-3
ATOL = 1e-9  # the engines' agreement (tests/test_native.py), scaled by the torque
GUARDS = InputGuards(position_min=-3.0, position_max=3.0, velocity_limit=20.0, max_missed=5)


def pair(scenario, name, limits=None, guards=GUARDS, **options):
    """The compiled step and its Python twin, each over its own controller built alike."""
    compiled_parts, python_parts = scenario_step(scenario, name), scenario_step(scenario, name)
    spec = step_spec(
        compiled_parts.controller,
        compiled_parts.reference,
        limits,
        guards,
        dynamics="pinocchio",
        **options,
    )
    twin = ControllerStep(python_parts.controller, python_parts.reference, limits, guards, **options)
    return CompiledStep(spec), twin


def both(scenario, name, engine, **options):
    """The compiled step or its twin (``engine`` "compiled" or "python")."""
    compiled, twin = pair(scenario, name, **options)
    return compiled if engine == "compiled" else twin


def measured(reference, t):
    """A state near the reference at t: a tracking error of a few mrad, and its rate."""
    ref = reference(t)
    return ref.q + 0.02 * np.sin(3.0 * t + np.arange(3.0)), ref.v + 0.05 * np.cos(
        2.0 * t + np.arange(3.0)
    )


def states_equal(one, other) -> bool:
    """Whether two state records (or None) hold the same values, bit for bit."""
    if type(one) is not type(other):
        return False
    if one is None:
        return True
    return all(
        np.array_equal(np.asarray(getattr(one, f.name)), np.asarray(getattr(other, f.name)))
        for f in dataclasses.fields(one)
    )


def assert_states_equal(one, other, label, exact=True):
    assert type(one) is type(other), f"{label}: {type(one).__name__} vs {type(other).__name__}"
    if one is None:
        return
    for field in dataclasses.fields(one):
        a, b = np.asarray(getattr(one, field.name)), np.asarray(getattr(other, field.name))
        if exact:
            np.testing.assert_array_equal(a, b, err_msg=f"{label}: {field.name}")
        else:
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12, err_msg=f"{label}: {field.name}")
