"""The real-time controller step: the compiled step against its Python twin, faults, limits, a plant.

Every registered law, on paper-exp's nominal model and reference (sampled, dt = 1 ms; the parts in
``tests/realtime_step_parts.py``); faults are injected by hand at fixed periods. The clock's
boundaries and the refused records are ``tests/test_realtime_step_checks.py``'s, the adapted
state's round trips and refused restores ``tests/test_realtime_step_state.py``'s.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from realtime_step_parts import (
    ADAPTING,
    ATOL,
    DT,
    NAMES,
    assert_states_equal,
    measured,
    pair,
    states_equal,
)

from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.plant.actuators import ActuatorLimits
from nnsmc_pin.realtime import CompiledStep, SafeCommand, StepStatus, scenario_step, step_spec
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.resolved_run import build_plant
from nnsmc_pin.simulation.simulator import simulate


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper-exp")


def faulty_schedule(reference, steps=300):
    """(t, q, v) per call with the faults of the twin test: NaN q, NaN v, inf, out of range, a
    time jump back (then resume), three missed periods, and a gap beyond max_missed."""
    frames, k = [], 0
    while len(frames) < steps:
        t = k * DT
        q, v = measured(reference, t)
        n = len(frames)
        action = None
        if n == 40:
            q = q.copy()
            q[0] = np.nan
        elif n == 50:
            v = v.copy()
            v[2] = np.nan
        elif n == 60:
            q = q.copy()
            q[1] = np.inf
        elif n == 70:
            q = q.copy()
            q[1] = 3.5  # above position_max
        elif n == 80:
            v = v.copy()
            v[0] = -25.0  # beyond velocity_limit
        elif n == 100:
            t = (k - 2) * DT  # back in time: TIME_JUMP, latched for the next frames too
        elif n == 104:
            action = "resume"
        elif n == 150:
            k += 3  # three missed periods: LATE
            t = k * DT
            q, v = measured(reference, t)
        elif n == 200:
            k += 7  # beyond max_missed = 5: TIME_JUMP
            t = k * DT
            q, v = measured(reference, t)
        elif n == 202:
            action = "resume"
        frames.append((t, q, v, action))
        k += 1
    return frames


def drive(step, frames):
    statuses, commands, laws = [], [], []
    out = np.zeros(3)
    for t, q, v, action in frames:
        if action == "resume":
            step.resume(t)
        statuses.append(int(step.step(t, q, v, out)))
        commands.append(out.copy())
        laws.append(np.array(step.law_torque))
    return statuses, np.array(commands), np.array(laws)


@pytest.mark.parametrize("name", NAMES)
def test_compiled_step_equals_its_python_twin_through_faults(scenario, name):
    limits = ActuatorLimits(np.array([40.0, 60.0, 30.0]), np.array([4e4, 4e4, 4e4]))
    compiled, twin = pair(scenario, name, limits)
    frames = faulty_schedule(scenario.reference)
    c_status, c_tau, c_law = drive(compiled, frames)
    p_status, p_tau, p_law = drive(twin, frames)
    assert c_status == p_status, f"{name}: statuses differ"
    expected = {
        40: 2,
        50: 2,
        60: 2,
        70: 3,
        80: 3,
        100: 5,
        101: 5,
        103: 5,
        104: 0,
        150: 1,
        200: 5,
        201: 5,
        202: 0,
    }
    assert {k: c_status[k] for k in expected} == expected, f"{name}: the injected faults' statuses"
    scale = max(1.0, float(np.abs(p_tau).max()))
    np.testing.assert_allclose(c_tau, p_tau, rtol=0.0, atol=ATOL * scale, err_msg=f"{name}: commands")
    good = [k for k, s in enumerate(c_status) if s <= 1]
    np.testing.assert_allclose(
        c_law[good], p_law[good], rtol=0.0, atol=ATOL * scale, err_msg=f"{name}: law torques"
    )
    assert compiled.counters == twin.counters, f"{name}: counters"
    # Each of the five faulted frames is a missed period for the next good one (LATE), and the gap
    # at frame 150 misses three.
    counts = compiled.counters
    assert (counts.late, counts.missed_periods, counts.time_jump) == (6, 5 + 3, 6), f"{name}: {counts}"
    assert_states_equal(compiled.state(), twin.state(), f"{name}: final state", exact=False)


@pytest.mark.parametrize("engine", ["compiled", "python"])
@pytest.mark.parametrize("name", NAMES)
def test_one_nan_frame_leaves_the_adapted_state_finite_and_unchanged(scenario, name, engine):
    compiled, twin = pair(scenario, name)
    step = compiled if engine == "compiled" else twin
    out = np.zeros(3)
    for k in range(60):
        assert step.step(k * DT, *measured(scenario.reference, k * DT), out) == StepStatus.OK
    before = step.state()
    gains = np.array(step.gains()) if engine == "compiled" else None
    q, v = measured(scenario.reference, 60 * DT)
    for bad in (np.array([np.nan, q[1], q[2]]), np.array([q[0], np.inf, q[2]])):
        assert step.step(60 * DT, bad, v, out) == StepStatus.NON_FINITE_STATE, name
        assert np.isfinite(out).all(), f"{name}: the safe command is finite"
    after = step.state()
    assert_states_equal(after, before, f"{name} ({engine}): state across a NaN frame")
    if after is not None:
        for field in dataclasses.fields(after):
            assert np.isfinite(np.asarray(getattr(after, field.name), dtype=float)).all(), field.name
    if gains is not None:
        np.testing.assert_array_equal(step.gains(), gains, err_msg=f"{name}: logged gains")
    assert step.step(61 * DT, *measured(scenario.reference, 61 * DT), out) == StepStatus.LATE, name
    # The test means something only if a good step does change the state at these states: the
    # late step's update must have moved it (a gain change that froze the law would show here).
    if name in ADAPTING:
        assert not states_equal(step.state(), before), f"{name} ({engine}): a good step adapts"


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_the_safe_command_is_the_clipped_nominal_gravity_unslowed(scenario, engine):
    limits = ActuatorLimits(np.array([50.0, 2.0, 50.0]), np.array([1.0, 1.0, 1.0]))  # 1 mN m per period
    for safe in SafeCommand:
        compiled, twin = pair(scenario, "smc", limits, safe=safe)
        step = compiled if engine == "compiled" else twin
        out = np.full(3, 7.0)
        nan = np.full(3, np.nan)
        assert step.step(0.0, nan, nan, out) == StepStatus.NON_FINITE_STATE
        np.testing.assert_array_equal(out, 0.0, err_msg="before any good step: zero")
        q, v = measured(scenario.reference, 0.0)
        assert step.step(0.0, q, v, out) == StepStatus.OK
        assert np.abs(out).max() <= 1e-3 + 1e-15, "the rate limit holds the law's first command"
        assert step.step(DT, nan, v, out) == StepStatus.NON_FINITE_STATE
        nominal = twin.controller.robot
        expected = limits.clip(nominal.gravity(q)) if safe == SafeCommand.GRAVITY_HOLD else np.zeros(3)
        np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12, err_msg=f"{safe.name}")
        np.testing.assert_allclose(step.command_sent, out, rtol=0, atol=0, err_msg="command_sent")
        if safe == SafeCommand.GRAVITY_HOLD:
            assert abs(out[1]) == 2.0, f"joint 2's gravity through its 2 N m limit, got {out}"


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_the_rate_and_torque_limits_act_on_the_command_not_on_the_update(scenario, engine):
    """nnsmc_fd's update reads the torque (its finite-difference history): it must be the law's."""
    limits = ActuatorLimits(np.array([3.0, 3.0, 3.0]), np.array([500.0, 500.0, 500.0]))
    compiled, twin = pair(scenario, "nnsmc_fd", limits)
    received = []
    update = twin.controller.update
    twin.controller.update = lambda *args: (received.append(np.array(args[4])), update(*args))  # type: ignore[method-assign]
    out, previous, twin_out = np.zeros(3), np.zeros(3), np.zeros(3)
    rate_acted = torque_acted = differs = False
    for k in range(40):
        state = measured(scenario.reference, k * DT)
        step = compiled if engine == "compiled" else twin
        step.step(k * DT, *state, out)
        if engine == "compiled":
            twin.step(k * DT, *state, twin_out)
        law = np.array(step.law_torque)
        np.testing.assert_array_equal(out, limits.apply(law, previous, DT), err_msg=f"period {k}")
        assert (np.abs(out - previous) <= 500.0 * DT + 1e-12).all() and (np.abs(out) <= 3.0).all()
        np.testing.assert_array_equal(
            received[-1], twin.law_torque, err_msg=f"period {k}: update receives the law's torque"
        )
        differs |= not np.array_equal(received[-1], out)
        rate_acted |= bool((np.abs(law - previous) > 500.0 * DT).any())
        torque_acted |= bool((np.abs(law) > 3.0).any())
        previous = out.copy()
    assert rate_acted and torque_acted and differs, "both limits must have acted, and the update seen"
    if engine == "compiled":  # the kernel's update was given what the twin's was: the law's torque
        assert_states_equal(compiled.state(), twin.state(), "the compiled update's", exact=False)


@pytest.mark.parametrize("name", ADAPTING)
def test_a_late_step_takes_one_update_with_the_laws_dt(scenario, name):
    compiled, twin = pair(scenario, name)
    calls = []
    update = twin.controller.update
    twin.controller.update = lambda *args: (calls.append(args[0]), update(*args))  # type: ignore[method-assign]
    out = np.zeros(3)
    times = [k * DT for k in range(30)] + [33 * DT, 34 * DT]
    for t in times:
        statuses = {
            int(step.step(t, *measured(scenario.reference, t), out)) for step in (compiled, twin)
        }
        assert len(statuses) == 1, f"{name}: statuses differ at t={t}"
    assert calls == times, f"{name}: one update per step taken, at its own t"
    assert compiled.counters.late == 1 and compiled.counters.missed_periods == 3, compiled.counters
    assert_states_equal(compiled.state(), twin.state(), f"{name}: after the late step", exact=False)


def drive_plant(scenario, name, steps, start):
    """The compiled step of ``name`` against the true plant in a Python loop from (q0, v0)."""
    parts = scenario_step(scenario, name)
    plant = build_plant(scenario, load_robot(scenario.robot))
    step = CompiledStep(step_spec(parts.controller, parts.reference, dynamics="pinocchio"))
    plant.load_payload(0.0)
    q, v = start[0].copy(), start[1].copy()
    plant.start(q, v)
    substeps = plant.substeps_for(DT, scenario.substeps)
    tau_cmd, qs = np.zeros((steps, 3)), np.zeros((steps, 3))
    out = np.zeros(3)
    for k in range(steps):
        t = k * DT
        qs[k] = q
        assert step.command(t, q, v, out) == StepStatus.OK, f"{name}: period {k}"
        tau_cmd[k] = step.law_torque
        plant.hold(tau_cmd[k], DT)
        step.adapt()
        q, v = plant.advance(t, q, v, DT, substeps)
    return tau_cmd, qs


@pytest.mark.parametrize("name", NAMES)
def test_a_step_against_the_plant_in_a_python_loop_equals_the_python_engines_run(scenario, name):
    """Against the Python engine (the specification, another implementation) within the engines'
    tolerance, and against the native sampled run (the same ControllerStep) bit for bit."""
    steps = 300
    runs = {
        engine: simulate(
            scenario,
            scenario_step(scenario, name).controller,
            mode="sampled",
            duration=steps * DT,
            engine=engine,
            dynamics="pinocchio",
        )
        for engine in ("python", "native")
    }
    tau_cmd, qs = drive_plant(scenario, name, steps, (runs["python"].q[0], runs["python"].v[0]))
    python = runs["python"]
    scale = max(1.0, float(np.abs(python.tau_cmd).max()))
    np.testing.assert_allclose(
        tau_cmd, python.tau_cmd, rtol=0.0, atol=ATOL * scale, err_msg=f"{name}: tau_cmd vs python"
    )
    np.testing.assert_allclose(qs, python.q, rtol=0.0, atol=ATOL, err_msg=f"{name}: q vs python")
    np.testing.assert_array_equal(tau_cmd, runs["native"].tau_cmd, err_msg=f"{name}: tau_cmd vs native")
    np.testing.assert_array_equal(qs, runs["native"].q, err_msg=f"{name}: q vs native")


def test_a_non_finite_reference_is_a_fault_in_both_engines(scenario):
    compiled, twin = pair(scenario, "nnsmc")
    bad = dataclasses.replace(compiled.spec.reference, offset=np.array([0.0, np.inf, 0.0]))
    compiled = CompiledStep(dataclasses.replace(compiled.spec, reference=bad))
    good = twin.reference

    def reference(t):
        sample = good(t)
        return type(sample)(sample.q + np.array([0.0, np.inf, 0.0]), sample.v, sample.a)

    twin.reference = reference
    out = np.zeros(3)
    q, v = measured(good, 0.0)
    for step in (compiled, twin):
        assert step.step(0.0, q, v, out) == StepStatus.NON_FINITE_REFERENCE
        np.testing.assert_array_equal(out, 0.0, err_msg="no good step yet: zero")
        assert step.counters.non_finite_reference == 1
