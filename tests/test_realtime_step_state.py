"""The real-time step's adapted state: its round trip, a warm start from a run, refused restores.

Both engines on paper-exp (``tests/realtime_step_parts.py``). A refused restore is tried on every
field of every adapting law's state, in the kernel itself (``CompiledStep.native``, whose checks
are the ones a C++ loop meets) and through both engines' ``restore``.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from realtime_step_parts import ADAPTING, DT, NAMES, assert_states_equal, pair

from nnsmc_pin.boundary import to_kernel
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.realtime import CompiledStep, StepStatus, controller_state, scenario_step, step_spec
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.compiled_kernel import _core
from nnsmc_pin.simulation.simulator import simulate


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper-exp")


@pytest.mark.parametrize("name", ADAPTING)
def test_state_round_trip_and_warm_start_from_a_simulated_run(scenario, name):
    periods = 150
    run_parts, continued_parts = scenario_step(scenario, name), scenario_step(scenario, name)
    shorter = simulate(
        scenario, run_parts.controller, duration=periods * DT, engine="native", dynamics="pinocchio"
    )
    longer = simulate(
        scenario,
        continued_parts.controller,
        duration=(periods + 1) * DT,
        engine="native",
        dynamics="pinocchio",
    )
    assert shorter.tau_cmd.shape[0] == periods
    fresh = scenario_step(scenario, name)
    step = CompiledStep(step_spec(fresh.controller, fresh.reference, dynamics="pinocchio"))
    final = controller_state(run_parts.controller)
    step.restore(final)
    assert_states_equal(step.state(), final, f"{name}: restore then state")
    out = np.zeros(3)
    assert step.step(periods * DT, longer.q[periods], longer.v[periods], out) == StepStatus.OK
    np.testing.assert_array_equal(
        step.law_torque, longer.tau_cmd[periods], err_msg=f"{name}: warm start vs the run continued"
    )
    again = CompiledStep(step_spec(run_parts.controller, run_parts.reference, dynamics="pinocchio"))
    assert_states_equal(again.state(), final, f"{name}: a record of the controller after the run")


def wrong_shape(value):
    array = np.asarray(value, dtype=float)
    return np.zeros(7) if array.ndim == 1 else np.zeros((4, array.shape[1]))


@pytest.mark.parametrize("name", ADAPTING)
def test_the_kernel_refuses_every_field_of_a_wrong_shape_or_not_finite(scenario, name):
    compiled, _ = pair(scenario, name)
    own = compiled.state()
    for field in dataclasses.fields(own):
        value = getattr(own, field.name)
        if field.name == "observed":
            bad = [(3, "observed is 3")]
        else:
            nan = np.array(value, dtype=float)
            nan.flat[-1] = np.nan
            bad = [(wrong_shape(value), f"{field.name} has shape"), (nan, f"{field.name} is not finite")]
        for wrong, match in bad:
            state = to_kernel(dataclasses.replace(own, **{field.name: wrong}), _core)
            with pytest.raises(ValueError, match=match):
                compiled.native.restore(state)
    assert_states_equal(compiled.state(), own, f"{name}: refused restores change nothing")


def out_of_bounds(name, state, spec):
    """(field, a state with one value outside its bound, the bound's text) per bound of the law."""
    cases = []
    if name.startswith("nnsmc"):
        weights = np.array(state.weights)
        weights[2, 0] = np.asarray(spec.adaptation.upper)[2, 0] + 1.0
        cases.append(("weights", dataclasses.replace(state, weights=weights), "at (2, 0)"))
        weights = np.array(state.weights)
        weights[1, 1] = 0.0
        cases.append(("weights", dataclasses.replace(state, weights=weights), "at (1, 1)"))
        mean_square = np.array(state.mean_square)
        mean_square[0, 2] = -1.0
        cases.append(("mean_square", dataclasses.replace(state, mean_square=mean_square), "-1"))
        if name == "nnsmc_fd":
            estimate = np.array(state.estimate)
            estimate[0] = -1e-4
            cases.append(("estimate", dataclasses.replace(state, estimate=estimate), "-0.0001"))
    elif name == "asmc":
        alpha = np.array(spec.max_switching_gain) + 1.0
        cases.append(("switching_gain", dataclasses.replace(state, switching_gain=alpha), "at (0, 0)"))
    elif name == "slotine_li":
        theta = np.array(state.parameters)
        theta[10] = -1.0  # the second body's mass
        cases.append(("parameters", dataclasses.replace(state, parameters=theta), "at (10"))
    return cases


@pytest.mark.parametrize("name", ADAPTING)
def test_restore_refuses_values_outside_the_laws_bounds_in_both_engines(scenario, name):
    compiled, twin = pair(scenario, name)
    own, law = compiled.state(), compiled.spec.controller.law
    cases = out_of_bounds(name, own, law)
    assert cases or name == "super_twisting", f"{name}: no bounds tried"  # z is unbounded
    for field, state, where in cases:
        for step in (compiled, twin):
            with pytest.raises(ConfigurationError, match=rf"{field} is .*outside the law's bounds"):
                step.restore(state)
            with pytest.raises(ConfigurationError, match=re.escape(where)):
                step.restore(state)
            assert_states_equal(step.state(), own, f"{name}: a refused {field} changes nothing")


@pytest.mark.parametrize("name", NAMES)
def test_restore_refuses_another_laws_state_or_wrong_sizes(scenario, name):
    compiled, twin = pair(scenario, name)
    own = compiled.state()
    other_name = "asmc" if name != "asmc" else "super_twisting"
    foreign = controller_state(scenario_step(scenario, other_name).controller)
    for step in (compiled, twin):
        with pytest.raises(ConfigurationError, match="restore"):
            step.restore(foreign)
        if own is not None:
            for field in dataclasses.fields(own):
                if field.name == "observed":
                    continue
                wrong = dataclasses.replace(own, **{field.name: wrong_shape(getattr(own, field.name))})
                with pytest.raises(ConfigurationError, match=field.name):
                    step.restore(wrong)
            assert_states_equal(step.state(), own, f"{name}: a refused restore changes nothing")
