"""The bench integrated to its stated accuracy across its kinks (issue 26 §2), in both engines.

A step over which one of the bench's switching functions (:mod:`nnsmc_pin.plant.hydraulics.kinks`)
changes sign is replaced by one to just before the zero and a short one across it: over the kink
the embedded error estimate misses the true error (about 20 times, issue 26). The runs read the
true state and use Pinocchio's calls, as :mod:`nnsmc_pin.studies.bench_accuracy`, whose table
``docs/guides/hydraulic-bench.md`` quotes.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from nnsmc_pin.plant.kink_location import KINK_WINDOW, kink_bracket, kink_plan
from nnsmc_pin.studies.bench_accuracy import (
    accuracy_scenario,
    accuracy_table,
    bench_run,
    markdown,
)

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


@pytest.mark.parametrize("loop, law", [("valve", "nnsmc"), ("sampled", "smc")])
def test_the_python_engine_locates_the_same_kinks(loop, law):
    """Both engines take the same steps around the kinks: equal to 1e-9 rad."""
    scenario = accuracy_scenario(loop)
    native, _ = bench_run(scenario, law, PYTHON_DURATION)
    python, _ = bench_run(scenario, law, PYTHON_DURATION, engine="python")
    np.testing.assert_allclose(python, native, rtol=0.0, atol=1e-9, err_msg=f"{loop} {law}")


def guide_table() -> str:
    """The accuracy table of the bench guide, as printed there."""
    text = GUIDE.read_text(encoding="utf-8")
    match = re.search(r"^\| loop \| law \| RK4 over.*?(?=\n\n)", text, re.S | re.M)
    assert match, "the bench guide has no accuracy table"
    return match.group(0)


def test_the_guides_accuracy_table_is_the_studys(rows):
    """``python -m nnsmc_pin.studies.bench_accuracy --duration 0.2 --substeps 512 --repeats 0``."""
    assert guide_table() == markdown(rows, KINK_DENSE), markdown(rows, KINK_DENSE)
