"""The bench integrated to its stated accuracy across its kinks (issue 26 §2), in both engines.

The error-controlled steps end just past the first zero a step crosses of the bench's switching
functions (:mod:`nnsmc_pin.plant.hydraulics.kinks`): there the embedded error estimate misses the
true error (about 20 times, issue 26). The runs read the true state and use Pinocchio's calls, as
:mod:`nnsmc_pin.studies.bench_accuracy`, whose table ``docs/guides/hydraulic-bench.md`` quotes.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from nnsmc_pin.plant.step_control import KINK_WINDOW, kink_bracket, kink_plan
from nnsmc_pin.studies.bench_accuracy import (
    RULE_BEFORE,
    AccuracyRow,
    Reference,
    accuracy_scenario,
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
"""RK4 steps per period of the reference over :data:`KINK_DENSE`; the guide's table gives the
count at which halving the step moves ``q`` by less than 1e-8 rad."""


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
def references():
    """Converged RK4 over the kink-dense start, per loop and law."""
    return {
        (loop, law): bench_run(accuracy_scenario(loop), law, KINK_DENSE, substeps=REFERENCE_SUBSTEPS)[0]
        for loop in ("valve", "torque", "sampled")
        for law in ("smc", "nnsmc")
    }


@pytest.mark.parametrize("loop", ["valve", "torque", "sampled"])
@pytest.mark.parametrize("law", ["smc", "nnsmc"])
def test_the_kinks_located_hold_the_bench_within_the_target_in_both_engines(references, loop, law):
    scenario = accuracy_scenario(loop)
    native, _ = bench_run(scenario, law, KINK_DENSE)
    error = float(np.abs(native - references[loop, law]).max())
    assert error < TARGET, f"{loop} {law}: {error:.2e} rad from converged RK4"
    python, _ = bench_run(scenario, law, 0.05, engine="python")
    np.testing.assert_allclose(
        python, native[: python.shape[0]], rtol=0.0, atol=1e-9, err_msg=f"{loop} {law}: engines"
    )


def test_the_error_control_alone_misses_the_kinks(references):
    """The rule before issue 26 (no kink located): NNSMC's valve-mode run leaves the target."""
    scenario = accuracy_scenario("valve")
    alone, _ = bench_run(scenario, "nnsmc", KINK_DENSE, rule=RULE_BEFORE)
    error = float(np.abs(alone - references["valve", "nnsmc"]).max())
    assert error > 3 * TARGET, f"{error:.2e} rad"


def guide_table() -> str:
    """The accuracy table of the bench guide, as printed there."""
    text = GUIDE.read_text(encoding="utf-8")
    match = re.search(r"^\| loop \| law \| converged RK4.*?(?=\n\n)", text, re.S | re.M)
    assert match, "the bench guide has no accuracy table"
    return match.group(0)


def test_markdown_prints_the_guides_table_format():
    """The guide's table has the study's header; its numbers are the benchmark's 20 s runs."""
    row = AccuracyRow("valve", "smc", Reference(256, np.zeros((1, 3)), 1e-9), 1e-6, 1e-5, 1.2)
    header = markdown([row], 20.0).splitlines()[:2]
    assert guide_table().splitlines()[:2] == header
