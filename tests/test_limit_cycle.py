"""The limit-cycle study (issue 17 §3): its oscillation detector, the K-limit search and the box."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.studies.gain_box import limited_box, nnsmc_box
from nnsmc_pin.studies.oscillation import sliding_oscillation, sustained
from nnsmc_pin.studies.stability_limit import stability_limit

DT = 1e-3


def test_detector_finds_frequency_amplitude_and_onset_of_a_synthetic_cycle(rng):
    # A 0.2 Hz reference motion, noise, and a 17.3 Hz oscillation of amplitude 0.5 from 6 s on.
    t = np.arange(0.0, 12.0, DT)
    slow = 2.0 * np.sin(2 * np.pi * 0.2 * t)
    cycle = np.where(t >= 6.0, 0.5 * np.sin(2 * np.pi * 17.3 * t), 0.0)
    burst = np.where((t >= 2.0) & (t < 3.0), 0.5 * np.sin(2 * np.pi * 40.0 * t), 0.0)  # dies out
    signal = np.column_stack([slow + cycle + 1e-3 * rng.standard_normal(t.size), slow + burst])
    oscillation = sliding_oscillation(signal, DT)
    late = oscillation.time >= 6.0
    np.testing.assert_allclose(oscillation.frequency[late, 0], 17.3, atol=0.1, err_msg="frequency")
    np.testing.assert_allclose(oscillation.amplitude[late, 0], 0.5, rtol=0.02, err_msg="amplitude")
    first, second = sustained(oscillation, threshold=0.1)
    # The first window above threshold overlaps 6 s by more than a hop of 0.25 s.
    assert 5.0 < first.onset <= 6.0, first
    np.testing.assert_allclose(
        first.frequency, 17.3, atol=0.1, err_msg="frequency of the first sustained cycle"
    )
    assert math.isnan(second.onset), "a burst that dies out is no limit cycle"


def test_box_from_limits_bounds_the_loop_gain_and_only_lowers_bounds():
    bench = load_scenario("paper-bench")
    before = nnsmc_box(bench)
    limits = np.array([18.0, math.inf, 21.0])
    box = limited_box(bench, limits, margin=0.9)
    loop = box.upper[1] * (box.upper[2] + box.upper[3])
    np.testing.assert_allclose(
        loop[[0, 2]], 0.9 * limits[[0, 2]], rtol=1e-12, err_msg="loop gain at the bound"
    )
    np.testing.assert_array_equal(
        box.upper[:, 1], before.upper[:, 1], err_msg="an inf limit keeps its box"
    )
    assert np.all(box.upper <= before.upper) and np.all(box.lower <= box.upper)
    naive = limited_box(bench, limits, margin=0.9, on_loop_gain=False)
    np.testing.assert_allclose(naive.upper[2, [0, 2]], 0.9 * limits[[0, 2]], err_msg="k1 only")
    np.testing.assert_array_equal(
        naive.upper[3], before.upper[3], err_msg="without the loop gain, k2's upper bound is kept"
    )


def test_k_limit_rises_with_valve_bandwidth_and_table2_k_is_stable():
    # 6 s runs (no payload) and a coarse grid: the ordering, not the page's numbers.
    grid = tuple(np.geomspace(12.5, 100.0, 7))
    slow_valves = stability_limit(2, 0.5, grid, bisections=2, duration=6.0)
    fast_valves = stability_limit(2, 2.0, grid, bisections=2, duration=6.0)
    assert slow_valves.amplitude[0] < 0.1 and fast_valves.amplitude[0] < 0.1, (
        "Table 2's K = 12.5 oscillates"
    )
    assert math.isfinite(slow_valves.unstable) and math.isfinite(fast_valves.unstable)
    assert slow_valves.unstable <= fast_valves.stable, (slow_valves, fast_valves)


def test_a_run_the_integrator_refuses_is_kept_apart_from_the_limit(monkeypatch):
    """A refused run (too many steps a period) ends no batch of the study and moves no limit."""
    from nnsmc_pin.exceptions import ConfigurationError, StepTooStiffError
    from nnsmc_pin.studies import stability_limit as study

    refused = StepTooStiffError("too stiff", 4097, 4096, 1e7, 1e-3)

    def execute_many(runs, engine, threads):
        if len(runs) > 1 or runs[0] >= 300.0:
            raise refused
        return [f"run at {runs[0]}"]

    monkeypatch.setattr(study, "_smc_run", lambda scenario, joint, gain, slope, duration: gain)
    monkeypatch.setattr(study, "execute_many", execute_many)
    outcomes = study._outcomes(None, 2, [100.0, 200.0, 400.0], 1.0, None, None)
    assert outcomes[:2] == ["run at 100.0", "run at 200.0"] and outcomes[2] is refused
    tried, peaks = np.array([100.0, 200.0, 400.0]), np.array([0.01, 0.5, np.nan])
    study._refused_below(tried, peaks, 200.0)  # above the first oscillating K: no matter
    with pytest.raises(ConfigurationError, match="K = 400 could not be integrated"):
        study._refused_below(tried, peaks, 500.0)
