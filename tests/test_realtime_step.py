"""The real-time controller step: the compiled step against its Python twin, faults, limits, state.

Every registered law, on paper-exp's nominal model and reference (sampled, dt = 1 ms). The
states the steps are fed are the reference's plus a tracking error (no plant) unless a test drives
the plant; faults are injected by hand at fixed periods.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.plant.actuators import ActuatorLimits
from nnsmc_pin.realtime import (
    CompiledStep,
    ControllerStep,
    InputGuards,
    SafeCommand,
    StepStatus,
    controller_state,
    scenario_step,
    step_spec,
)
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.resolved_run import build_plant
from nnsmc_pin.simulation.simulator import simulate

NAMES = list(CONTROLLERS)
ADAPTING = [
    name for name in NAMES if controller_state(scenario_step("paper-exp", name).controller) is not None
]
DT = 1e-3
ATOL = 1e-9  # the engines' agreement (tests/test_native.py), scaled by the torque
GUARDS = InputGuards(position_min=-3.0, position_max=3.0, velocity_limit=20.0, max_missed=5)


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper-exp")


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


def measured(reference, t):
    """A state near the reference at t: a tracking error of a few mrad, and its rate."""
    ref = reference(t)
    return ref.q + 0.02 * np.sin(3.0 * t + np.arange(3.0)), ref.v + 0.05 * np.cos(
        2.0 * t + np.arange(3.0)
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
    limits = ActuatorLimits(np.array([3.0, 3.0, 3.0]), np.array([500.0, 500.0, 500.0]))
    compiled, twin = pair(scenario, "pdg", limits)
    step = compiled if engine == "compiled" else twin
    out, previous = np.zeros(3), np.zeros(3)
    rate_acted = torque_acted = False
    for k in range(40):
        step.step(k * DT, *measured(scenario.reference, k * DT), out)
        law = np.array(step.law_torque)
        np.testing.assert_array_equal(out, limits.apply(law, previous, DT), err_msg=f"period {k}")
        assert (np.abs(out - previous) <= 500.0 * DT + 1e-12).all() and (np.abs(out) <= 3.0).all()
        rate_acted |= bool((np.abs(law - previous) > 500.0 * DT).any())
        torque_acted |= bool((np.abs(law) > 3.0).any())
        previous = out.copy()
    assert rate_acted and torque_acted, "both limits must have acted for the test to mean anything"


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


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_a_time_jump_latches_until_resume(scenario, engine):
    compiled, twin = pair(scenario, "asmc")
    step = compiled if engine == "compiled" else twin
    out = np.zeros(3)
    for k in range(10):
        step.step(k * DT, *measured(scenario.reference, k * DT), out)
    held = step.state()
    assert step.step(9.5 * DT, *measured(scenario.reference, 9.5 * DT), out) == StepStatus.TIME_JUMP
    for k in range(10, 15):  # on the grid again, but latched
        assert step.step(k * DT, *measured(scenario.reference, k * DT), out) == StepStatus.TIME_JUMP
        assert step.latched
    assert_states_equal(step.state(), held, f"{engine}: no update while latched")
    step.resume(15 * DT)
    assert not step.latched
    assert step.step(15 * DT, *measured(scenario.reference, 15 * DT), out) == StepStatus.OK
    assert step.counters.time_jump == 6 and step.counters.steps == 17, step.counters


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


@pytest.mark.parametrize("name", NAMES)
def test_a_step_against_the_plant_in_a_python_loop_equals_the_native_sampled_run(scenario, name):
    steps = 300
    parts = scenario_step(scenario, name)
    reference_run = simulate(
        scenario,
        scenario_step(scenario, name).controller,
        mode="sampled",
        duration=steps * DT,
        engine="native",
        dynamics="pinocchio",
    )
    plant = build_plant(scenario, load_robot(scenario.robot))
    step = CompiledStep(step_spec(parts.controller, parts.reference, dynamics="pinocchio"))
    plant.load_payload(0.0)
    q, v = reference_run.q[0].copy(), reference_run.v[0].copy()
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
    np.testing.assert_array_equal(
        tau_cmd, reference_run.tau_cmd, err_msg=f"{name}: tau_cmd, bit for bit"
    )
    np.testing.assert_array_equal(qs, reference_run.q, err_msg=f"{name}: q, bit for bit")


@pytest.mark.parametrize("name", NAMES)
def test_restore_refuses_another_laws_state_or_wrong_sizes(scenario, name):
    compiled, twin = pair(scenario, name)
    own = compiled.state()
    other_name = "asmc" if name != "asmc" else "super_twisting"
    other = scenario_step(scenario, other_name)
    foreign = controller_state(other.controller)
    for step in (compiled, twin):
        with pytest.raises(ConfigurationError, match="restore"):
            step.restore(foreign)
        if own is not None:
            first = dataclasses.fields(own)[0].name
            wrong = dataclasses.replace(own, **{first: np.zeros(7)})
            with pytest.raises(ConfigurationError, match=first):
                step.restore(wrong)
            nan = dataclasses.replace(own, **{first: np.full_like(getattr(own, first), np.nan)})
            with pytest.raises(ConfigurationError, match="not finite"):
                step.restore(nan)
            assert_states_equal(step.state(), own, f"{name}: a refused restore changes nothing")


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


@pytest.mark.parametrize(
    "guards, match",
    [
        (InputGuards(position_min=[0.0, 0.0]), "position_min"),
        (InputGuards(position_min=1.0, position_max=0.0), "position_min"),
        (InputGuards(velocity_limit=-1.0), "velocity_limit"),
        (InputGuards(position_max=np.nan), "position_max"),
        (InputGuards(max_missed=-1), "max_missed"),
    ],
)
def test_bad_guards_are_refused_by_name(scenario, guards, match):
    parts = scenario_step(scenario, "pd")
    with pytest.raises(ConfigurationError, match=match):
        step_spec(parts.controller, parts.reference, guards=guards, dynamics="pinocchio")
    with pytest.raises(ConfigurationError, match=match):
        ControllerStep(parts.controller, parts.reference, guards=guards)


def test_the_kernel_refuses_a_record_the_python_side_did_not_check(scenario):
    parts = scenario_step(scenario, "pd")
    spec = step_spec(parts.controller, parts.reference, dynamics="pinocchio")
    with pytest.raises(ConfigurationError, match="dt"):
        CompiledStep(dataclasses.replace(spec, dt=-1e-3))
    with pytest.raises(ConfigurationError, match="max_missed"):
        CompiledStep(dataclasses.replace(spec, max_missed=-2))
