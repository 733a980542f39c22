"""The bench integrated to its stated accuracy across its kinks (issue 26 §2), in both engines.

A step over which one of the bench's switching functions (:mod:`nnsmc_pin.plant.hydraulics.kinks`)
changes sign is replaced by one to just before the zero and a short one across it: over the kink
the embedded error estimate misses the true error (about 20 times, issue 26). The runs read the
true state and use Pinocchio's calls, as :mod:`nnsmc_pin.studies.bench_accuracy`, whose table
``docs/guides/hydraulic-bench.md`` quotes.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

from nnsmc_pin.plant.kink_location import KINK_WINDOW, kink_bracket, kink_plan, sliding
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.bench_accuracy import (
    RULE_NOW,
    accuracy_scenario,
    accuracy_table,
    bench_run,
    markdown,
)
from nnsmc_pin.studies.scenario_edits import with_valves
from nnsmc_pin.studies.stability_limit import TABLE2_SLOPE, _smc_run

GUIDE = Path(__file__).resolve().parents[1] / "docs" / "guides" / "hydraulic-bench.md"

TARGET = 1e-5
"""[rad] Issue 26's target against converged RK4: about 1/30 of an encoder count."""

KINK_DENSE = 0.2
"""[s] The runs' first seconds, where the start's transient saturates the valves and cracks the
check valves (the kink-densest part of the run)."""

REFERENCE_SUBSTEPS = 512
"""RK4 steps per loop sample (the 1 ms period, or the sampled loop's 0.2 ms) of the reference over
:data:`KINK_DENSE` (halving them moves ``q`` by less than a tenth of the target, which the test
checks)."""

PYTHON_DURATION = 0.1
"""[s] The engines' comparison."""

WHOLE_RUN = 20.0
"""[s] ``paper-bench`` whole: issue 26's target holds over it (valve NNSMC excepted: chaotic)."""

LONG = os.environ.get("NNSMC_PIN_PAGES_FULL") == "1"
"""Whether to run the whole-run tests (RK4 at 512 steps a period over 20 s, six times, and the
Python engine over 20 s, five times), as the pages' long sections."""


def test_kink_bracket_finds_the_first_zero_and_the_plan_crosses_it_in_a_short_step():
    """A crafted crossing: two switching functions, linear along the step, the second first."""
    g0, g1 = np.array([1.0, -2.0, 3.0]), np.array([-1.0, 6.0, 3.0])  # zeros at 0.5 and 0.25

    def values_at(theta):
        return g0 + theta * (g1 - g0)

    bracket = kink_bracket(g0, g1, values_at, KINK_WINDOW)
    assert bracket is not None
    lo, hi = bracket
    assert lo <= 0.25 <= hi and hi - lo <= 0.25 * KINK_WINDOW, bracket
    h = 1e-3
    (before, crosses_before), (across, crosses) = kink_plan(h, lo, KINK_WINDOW)
    assert not crosses_before and crosses
    assert before <= 0.25 * h <= before + across, (before, across)
    assert across == pytest.approx(0.5 * KINK_WINDOW * h)
    assert kink_plan(h, 0.0, KINK_WINDOW) == [(across, True)]  # a zero at the step's start
    assert kink_bracket(g0, 2.0 * g0, values_at, KINK_WINDOW) is None  # no sign change
    assert kink_bracket(np.zeros(3), g1, values_at, KINK_WINDOW) is None  # leaving a zero


def test_a_kink_met_again_at_the_start_of_the_step_after_a_crossing_is_a_slide():
    """Located again, a kink the state chatters across would be crossed in ever shorter steps."""
    assert sliding(0.0, after_crossing=True)
    assert not sliding(0.0, after_crossing=False)  # a kink at a step's start, met first
    assert not sliding(0.25, after_crossing=True)  # another kink, later in the step


def test_past_the_most_kinks_of_a_period_the_error_control_steps_alone(monkeypatch):
    """With a cap of 0 located kinks a period, a run is the run without location (Python engine)."""
    import nnsmc_pin.plant.hydraulics.stepping as stepping

    scenario = accuracy_scenario("valve")
    located, _ = bench_run(scenario, "nnsmc", 0.02, engine="python")
    monkeypatch.setattr(stepping, "KINK_MOST", 0)
    capped, _ = bench_run(scenario, "nnsmc", 0.02, engine="python")
    alone, _ = bench_run(scenario, "nnsmc", 0.02, rule=(1.0, *RULE_NOW[1:]), engine="python")
    np.testing.assert_array_equal(capped, alone, err_msg="q: capped at 0 kinks, and not located")
    assert np.abs(located - alone).max() > 0.0  # the valves' start crosses kinks


def test_a_joint_held_by_coulomb_friction_does_not_exhaust_the_step_cap():
    """SMC at Table 2's K on 40 Hz valves: joint 3 sticks at 6.25 s, its velocity crossing zero
    in every step. Before the slide rule each crossing was located again, in steps of 9e-8 s,
    until the period's 4096 steps ran out (StepTooStiffError at 6.2518 s)."""
    scenario = with_valves(load_scenario("paper-bench"), 0.5)
    run = _smc_run(scenario, 2, 12.5, TABLE2_SLOPE[2], 8.0)
    result = execute(run, "native")
    assert np.all(np.isfinite(result.q)) and result.t[-1] >= 8.0 - 2e-3


def test_the_torque_loops_command_is_continuous_but_kinked_where_its_flow_demand_passes_zero():
    """The first of ``InnerLoop.branches`` (kinks.py, item 10): where the flow demand passes zero
    the command's gain changes edges, so the command is continuous and its slope jumps. Chamber a's
    pressure of joint 3 moves the demand through zero; forward, the pressure drops of item 11 are
    those across the supply-to-a and b-to-tank edges."""
    from nnsmc_pin.model.robot import load_robot
    from nnsmc_pin.plant.hydraulics import HydraulicPlant, load_hydraulic_parameters

    plant = HydraulicPlant(load_robot("manipulator_3dof"), load_hydraulic_parameters())
    loop, q = plant.inner_loop, np.array([0.0, 0.3, 0.6])
    plant.reset(q, np.zeros(3))
    terms = plant.terms(plant.state, plant.tau_ref)
    tau, unit = plant.tau_ref + 5.0, np.array([0.0, 0.0, 1.0])

    def at(shift):  # (demand, drops, command) with chamber a of joint 3 shifted by `shift` [Pa]
        args = (tau, terms.jacobian, terms.ydot, terms.p_a + shift * unit, terms.p_b)
        demand, drop_a, drop_b = loop.branches(*args, terms.volume_a, terms.volume_b)
        return demand[2], (drop_a[2], drop_b[2]), loop.command(*args, terms.volume_a, terms.volume_b)[2]

    lo, hi = -5e6, 5e6  # the demand falls as chamber a's pressure rises
    assert at(lo)[0] > 0.0 > at(hi)[0]
    for _ in range(100):
        middle = 0.5 * (lo + hi)
        lo, hi = (middle, hi) if at(middle)[0] > 0.0 else (lo, middle)
    zero, step = 0.5 * (lo + hi), 1e3
    u = [at(zero + k * step)[2] for k in (-2, -1, 0, 1, 2)]
    assert abs(u[2]) < 1e-9 and abs(u[3] - u[1]) < 1e-3, "continuous across the zero"
    slope_forward, slope_back = (u[1] - u[0]) / step, (u[4] - u[3]) / step
    assert not np.isclose(slope_forward, slope_back, rtol=1e-2, atol=0.0), (slope_forward, slope_back)
    _, (drop_a, drop_b), _ = at(zero - step)  # forward
    ps, pt = loop.supply_pressure, loop.tank_pressure
    assert drop_a == pytest.approx(ps - (terms.p_a[2] + zero - step))
    assert drop_b == pytest.approx(terms.p_b[2] - pt)


@pytest.fixture(scope="module")
def rows():
    """The study's rows over the kink-dense start, against RK4 at :data:`REFERENCE_SUBSTEPS`."""
    return accuracy_table(KINK_DENSE, REFERENCE_SUBSTEPS, repeats=0)


def test_the_kinks_located_hold_the_bench_within_the_target(rows):
    """Valve, torque and sampled loop, SMC and NNSMC, in the kernel; RK4 itself converged."""
    for row in rows:
        assert row.reference.change < 0.1 * TARGET, row.reference.change
        assert row.error < TARGET, f"{row.loop} {row.law}: {row.error:.2e} rad from RK4"


def test_the_rule_before_misses_the_kinks(rows):
    """The rule before issue 26 (no kink located): NNSMC's valve-mode run leaves the target."""
    (valve_nnsmc,) = [row for row in rows if (row.loop, row.law) == ("valve", "nnsmc")]
    assert valve_nnsmc.error_before > 3 * TARGET, valve_nnsmc.error_before


@pytest.mark.parametrize("loop, law", [("valve", "nnsmc"), ("torque", "nnsmc"), ("sampled", "smc")])
def test_the_python_engine_locates_the_same_kinks(loop, law):
    """Both engines take the same steps around the kinks: equal to 1e-9 rad."""
    scenario = accuracy_scenario(loop)
    native, _ = bench_run(scenario, law, PYTHON_DURATION)
    python, _ = bench_run(scenario, law, PYTHON_DURATION, engine="python")
    np.testing.assert_allclose(python, native, rtol=0.0, atol=1e-9, err_msg=f"{loop} {law}")


def guide_table(duration: float = KINK_DENSE) -> str:
    """The bench guide's accuracy table over ``duration`` [s], as printed there."""
    text = GUIDE.read_text(encoding="utf-8")
    head = re.escape(f"| loop | law | RK4 over {duration:g} s")
    match = re.search(rf"^{head}.*?(?=\n\n)", text, re.S | re.M)
    assert match, f"the bench guide has no accuracy table over {duration:g} s"
    return match.group(0)


def test_the_guides_accuracy_table_is_the_studys(rows):
    """``python -m nnsmc_pin.studies.bench_accuracy --duration 0.2 --substeps 512 --repeats 0``."""
    assert guide_table() == markdown(rows, KINK_DENSE), markdown(rows, KINK_DENSE)


WHOLE_SUBSTEPS = 512
"""RK4's steps per 1 ms period over the whole run (a quarter of them per sampled-loop sample)."""


@pytest.fixture(scope="module")
def whole_rows():
    """The study's rows over the whole run (:data:`WHOLE_RUN`), untimed."""
    if not LONG:
        pytest.skip("about 15 minutes of runs; NNSMC_PIN_PAGES_FULL=1 runs them")
    return accuracy_table(WHOLE_RUN, WHOLE_SUBSTEPS, repeats=0, per_period=True)


@pytest.mark.slow
def test_the_whole_run_holds_the_target(whole_rows):
    """Issue 26's target over the whole 20 s run in every loop and law but valve-mode NNSMC, whose
    run is chaotic (a start moved by 1e-12 rad moves it by 1e-2: the bench guide)."""
    for row in whole_rows:
        if (row.loop, row.law) == ("valve", "nnsmc"):
            assert row.reference.change > TARGET  # chaotic: RK4's own halving moves it
            continue
        assert row.reference.change < 0.1 * TARGET, (row.loop, row.law, row.reference.change)
        assert row.error < TARGET, f"{row.loop} {row.law}: {row.error:.2e} rad from RK4"


@pytest.mark.slow
def test_the_guides_whole_run_table_is_the_studys(whole_rows):
    """``python -m nnsmc_pin.studies.bench_accuracy --duration 20 --substeps 512 --per-period
    --repeats 0``."""
    assert guide_table(WHOLE_RUN) == markdown(whole_rows, WHOLE_RUN), markdown(whole_rows, WHOLE_RUN)


@pytest.mark.slow
@pytest.mark.skipif(not LONG, reason="about 5 minutes; NNSMC_PIN_PAGES_FULL=1 runs it")
@pytest.mark.parametrize(
    "loop, law",
    [("valve", "smc"), ("torque", "smc"), ("torque", "nnsmc"), ("sampled", "smc"), ("sampled", "nnsmc")],
)
def test_the_engines_agree_over_the_whole_run(loop, law):
    """The Python engine equals the kernel to 1e-9 rad over the whole 20 s run (valve-mode NNSMC,
    chaotic, aside)."""
    scenario = accuracy_scenario(loop)
    native, _ = bench_run(scenario, law, WHOLE_RUN)
    python, _ = bench_run(scenario, law, WHOLE_RUN, engine="python")
    np.testing.assert_allclose(python, native, rtol=0.0, atol=1e-9, err_msg=f"{loop} {law}")
