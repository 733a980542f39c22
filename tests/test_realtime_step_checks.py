"""The real-time step's clock at its boundaries, the records it refuses, and its closed sets.

Both engines (the compiled step and its Python twin, ``tests/realtime_step_parts.py``) on
paper-exp's nominal model and reference; a frame is the reference's state plus a tracking error.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from realtime_step_parts import DT, assert_states_equal, both, measured, pair

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.realtime import (
    CompiledStep,
    ControllerStep,
    InputGuards,
    SafeCommand,
    StepStatus,
    scenario_step,
    step_spec,
)
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.compiled_kernel import _core

ENGINES = ["compiled", "python"]


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper-exp")


def run(step, reference, times, out=None):
    """The statuses of one step per t of ``times``."""
    out = np.zeros(3) if out is None else out
    return [int(step.step(t, *measured(reference, t), out)) for t in times]


@pytest.mark.parametrize("engine", ENGINES)
def test_a_time_jump_latches_until_resume(scenario, engine):
    step = both(scenario, "asmc", engine)
    run(step, scenario.reference, [k * DT for k in range(10)])
    held = step.state()
    assert run(step, scenario.reference, [9.5 * DT]) == [StepStatus.TIME_JUMP]
    for k in range(10, 15):  # on the grid again, but latched
        assert run(step, scenario.reference, [k * DT]) == [StepStatus.TIME_JUMP]
        assert step.latched
    assert_states_equal(step.state(), held, f"{engine}: no update while latched")
    step.resume(15 * DT)
    assert not step.latched
    assert run(step, scenario.reference, [15 * DT]) == [StepStatus.OK]
    assert step.counters.time_jump == 6 and step.counters.steps == 17, step.counters


@pytest.mark.parametrize("engine", ENGINES)
def test_a_gap_of_max_missed_plus_one_periods_is_late_and_one_more_is_a_time_jump(scenario, engine):
    """GUARDS' max_missed = 5: a gap of 6 periods misses 5 (LATE), of 7 misses 6 (TIME_JUMP)."""
    for gap, expected in ((6, StepStatus.LATE), (7, StepStatus.TIME_JUMP)):
        step = both(scenario, "smc", engine)
        statuses = run(step, scenario.reference, [0.0, DT, (1 + gap) * DT])
        assert statuses == [StepStatus.OK, StepStatus.OK, expected], f"{engine}: gap {gap}"


@pytest.mark.parametrize("engine", ENGINES)
def test_the_grid_tolerance_is_a_fraction_of_a_period(scenario, engine):
    """Within time_tolerance (0.25 period by default) on time; beyond it a TIME_JUMP."""
    for offset, expected in ((0.2, StepStatus.OK), (-0.2, StepStatus.OK), (0.3, StepStatus.TIME_JUMP)):
        step = both(scenario, "smc", engine)
        statuses = run(step, scenario.reference, [0.0, DT, (2 + offset) * DT])
        assert statuses[-1] == expected, f"{engine}: {offset} period off the grid"
    step = both(scenario, "smc", engine, guards=InputGuards(time_tolerance=0.1))
    assert run(step, scenario.reference, [0.0, 1.2 * DT])[-1] == StepStatus.TIME_JUMP, engine


@pytest.mark.parametrize("engine", ENGINES)
def test_a_clock_far_from_zero_stays_on_the_grid(scenario, engine):
    """t = 1e7 s + k dt rounds by about 1e-9 s: 2000 steps on time (a 1e-6-period tolerance
    latched at the sixth)."""
    step = both(scenario, "pd", engine)
    statuses = run(step, scenario.reference, [1e7 + k * DT for k in range(2000)])
    assert set(statuses) == {StepStatus.OK}, f"{engine}: {statuses.count(StepStatus.TIME_JUMP)} jumps"


@pytest.mark.parametrize("engine", ENGINES)
def test_a_burst_of_more_than_max_missed_faulted_frames_latches(scenario, engine):
    """Faulted frames do not advance the clock: after 5 NaN frames the good one is LATE, after 6
    (more than max_missed = 5 periods without a good step) a latched TIME_JUMP."""
    nan = np.full(3, np.nan)
    for burst, expected in ((5, StepStatus.LATE), (6, StepStatus.TIME_JUMP)):
        step, out = both(scenario, "asmc", engine), np.zeros(3)
        assert run(step, scenario.reference, [0.0]) == [StepStatus.OK]
        for k in range(1, burst + 1):
            assert step.step(k * DT, nan, nan, out) == StepStatus.NON_FINITE_STATE
        assert run(step, scenario.reference, [(burst + 1) * DT]) == [expected], f"{engine}: {burst}"
        assert step.latched == (expected == StepStatus.TIME_JUMP)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_fault_on_the_first_step_leaves_the_clock_unstarted(scenario, engine):
    step, out, nan = both(scenario, "smc", engine), np.zeros(3), np.full(3, np.nan)
    assert step.step(0.0, nan, nan, out) == StepStatus.NON_FINITE_STATE
    assert run(step, scenario.reference, [0.37 * DT, 1.37 * DT]) == [StepStatus.OK, StepStatus.OK]


@pytest.mark.parametrize("engine", ENGINES)
def test_resume_with_a_non_finite_t_restarts_the_clock(scenario, engine):
    step = both(scenario, "smc", engine)
    run(step, scenario.reference, [0.0, DT])
    assert run(step, scenario.reference, [np.nan]) == [StepStatus.TIME_JUMP] and step.latched
    step.resume(np.nan)
    assert not step.latched
    assert run(step, scenario.reference, [7.4 * DT, 8.4 * DT]) == [StepStatus.OK, StepStatus.OK]


@pytest.mark.parametrize("engine", ENGINES)
def test_a_non_finite_law_torque_is_a_fault_with_the_safe_command(scenario, engine):
    """PD on a finite but huge q (no position guard): kp (q_d - q) overflows to inf."""
    step = both(scenario, "pd", engine, guards=InputGuards(), safe=SafeCommand.ZERO)
    out = np.full(3, 7.0)
    q, v = measured(scenario.reference, 0.0)
    q[0] = 1e307
    assert step.step(0.0, q, v, out) == StepStatus.NON_FINITE_TORQUE
    assert not np.isfinite(step.law_torque).all(), f"{engine}: the law's torque overflowed"
    np.testing.assert_array_equal(out, 0.0, err_msg=f"{engine}: the safe command")
    assert step.counters.non_finite_torque == 1


def test_the_kernels_enums_are_the_python_enums():
    for python, kernel in ((StepStatus, _core.StepStatus), (SafeCommand, _core.SafeCommand)):
        bound = {member.name: int(member.value) for member in kernel}  # nanobind's enum.Enum
        assert bound == {member.name: member.value for member in python}, python.__name__


@pytest.mark.parametrize(
    "guards, match",
    [
        (InputGuards(position_min=[0.0, 0.0]), "position_min"),
        (InputGuards(position_min=1.0, position_max=0.0), "position_min"),
        (InputGuards(velocity_limit=-1.0), "velocity_limit"),
        (InputGuards(position_max=np.nan), "position_max"),
        (InputGuards(max_missed=-1), "max_missed"),
        (InputGuards(time_tolerance=0.5), "time_tolerance"),
    ],
)
def test_bad_guards_are_refused_by_name(scenario, guards, match):
    parts = scenario_step(scenario, "pd")
    with pytest.raises(ConfigurationError, match=match):
        step_spec(parts.controller, parts.reference, guards=guards, dynamics="pinocchio")
    with pytest.raises(ConfigurationError, match=match):
        ControllerStep(parts.controller, parts.reference, guards=guards)


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("dt", -1e-3, "dt is -0.001"),
        ("max_missed", -2, "max_missed is -2"),
        ("time_tolerance", 0.75, "time_tolerance is 0.75"),
    ],
)
def test_the_kernel_refuses_a_record_the_python_side_did_not_check(scenario, field, value, match):
    parts = scenario_step(scenario, "pd")
    spec = step_spec(parts.controller, parts.reference, dynamics="pinocchio")
    with pytest.raises(ConfigurationError, match=match):
        CompiledStep(dataclasses.replace(spec, **{field: value}))


@pytest.mark.parametrize("name", ["asmc", "super_twisting", "slotine_li", "nnsmc"])
def test_a_step_period_other_than_the_laws_dt_is_refused_naming_both(scenario, name):
    parts = scenario_step(scenario, name)
    spec = step_spec(parts.controller, parts.reference, dynamics="pinocchio")
    with pytest.raises(ConfigurationError, match=r"dt is 0.002 s, but the law's own period .* is 0.001"):
        CompiledStep(dataclasses.replace(spec, dt=2e-3))
    with pytest.raises(ConfigurationError, match=r"dt = 0.002 s differs from the law's own dt = 0.001"):
        ControllerStep(parts.controller, parts.reference, dt=2e-3)


@pytest.mark.parametrize(
    "name, field",
    [
        ("pd", "kp"),
        ("smc", "slope"),
        ("asmc", "switching_gain"),
        ("asmc", "max_switching_gain"),
        ("super_twisting", "k1"),
        ("slotine_li", "adaptation_gain"),
        ("nnsmc", "weights"),
    ],
)
def test_every_laws_shapes_are_checked_before_a_step_indexes_them(scenario, name, field):
    parts = scenario_step(scenario, name)
    spec = step_spec(parts.controller, parts.reference, dynamics="pinocchio")
    law = spec.controller.law
    value = np.asarray(getattr(law, field))
    short = value[:-1] if value.ndim == 1 else value[:, :-1]
    law = dataclasses.replace(law, **{field: short})
    controller = dataclasses.replace(spec.controller, law=law)
    with pytest.raises(ConfigurationError, match=rf"\.{field} has shape \({short.shape[0]}"):
        CompiledStep(dataclasses.replace(spec, controller=controller))


def test_a_frame_of_the_wrong_size_is_a_configuration_error_naming_it(scenario):
    compiled, _ = pair(scenario, "pd")
    with pytest.raises(ConfigurationError, match="q has 2 entries, expected 3"):
        compiled.step(0.0, np.zeros(2), np.zeros(3), np.zeros(3))
    with pytest.raises(ConfigurationError, match="out has 4 entries, expected 3"):
        compiled.step(0.0, np.zeros(3), np.zeros(3), np.zeros(4))
