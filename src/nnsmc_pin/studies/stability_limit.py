"""The robust gain K of eq. (14) at which SMC's joint enters a limit cycle on the bench, by simulation.

SMC keeps Table 2's gains except one joint's K, raised step by step (:func:`stability_limit`); a
run oscillates when a window of its load pressure holds more than :data:`~.oscillation.THRESHOLD`
supply pressures in :data:`~.oscillation.BAND`: a simulation, not a linearization.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.controllers.table2 import TABLE2_ROBUST_GAIN, TABLE2_SLOPE
from nnsmc_pin.exceptions import ConfigurationError, StepTooStiffError
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.simulator import execute_many
from nnsmc_pin.studies.experiment import controller_run
from nnsmc_pin.studies.oscillation import THRESHOLD, run_oscillation
from nnsmc_pin.studies.scenario_edits import with_gains, with_valves

Array = NDArray[np.float64]


class StabilityLimit(NamedTuple):
    """The robust gain K at which SMC's joint enters a limit cycle.

    Attributes:
        joint: The joint (0-based).
        valve_scale: Factor on the valves' natural frequency.
        slope: The joint's lambda [1/s].
        stable: Highest K [N m s/rad] found without a limit cycle.
        unstable: Lowest K [N m s/rad] found with one (inf if none up to the grid's end).
        gains: Every K tried, ascending. Shape (g,).
        amplitude: The largest window amplitude after the first second, per K [supply pressures].
        frequency: The dominant frequency [Hz] of that window, per K. Shape (g,).
    """

    joint: int
    valve_scale: float
    slope: float
    stable: float
    unstable: float
    gains: Array
    amplitude: Array
    frequency: Array

    @property
    def onset_frequency(self) -> float:
        """Dominant frequency [Hz] of the run at :attr:`unstable`, the limit cycle as it appears."""
        hit = np.flatnonzero(self.gains == self.unstable)
        return float(self.frequency[hit[0]]) if hit.size else math.nan


def _smc_run(scenario: Scenario, joint: int, gain: float, slope: float, duration: float | None) -> Any:
    """SMC with Table 2's gains but ``joint``'s K and lambda, as a resolved run."""
    robust = np.array(TABLE2_ROBUST_GAIN)
    slopes = np.array(TABLE2_SLOPE)
    robust[joint], slopes[joint] = gain, slope
    return controller_run(
        with_gains(scenario, "smc", robust_gain=robust, slope=slopes), "smc", duration=duration
    )


def _outcomes(
    scenario: Scenario,
    joint: int,
    gains: Sequence[float] | Array,
    slope: float,
    threads: int | None,
    duration: float | None,
) -> list[Any]:
    """Each K's run, its divergence, or the integrator's refusal (a period that needs too many steps).

    The runs go in one batch; a refusal ends a batch, so then each run goes alone, and a refused
    run gives its error as a diverged one does.
    """
    try:
        return execute_many(
            [_smc_run(scenario, joint, g, slope, duration) for g in gains], "native", threads
        )
    except StepTooStiffError:
        pass
    outcomes: list[Any] = []
    for gain in gains:
        try:
            outcomes += execute_many(
                [_smc_run(scenario, joint, gain, slope, duration)], "native", threads
            )
        except StepTooStiffError as e:
            outcomes.append(e)
    return outcomes


def _peak_amplitudes(
    scenario: Scenario,
    joint: int,
    gains: Sequence[float] | Array,
    slope: float,
    threads: int | None,
    duration: float | None,
) -> tuple[Array, Array]:
    """Per K of ``gains``: SMC's largest window amplitude of ``joint`` after 1 s, and its frequency.

    A diverged run is past any limit (amplitude inf); a run the integrator refused has none (NaN).
    """
    peaks, frequencies = [], []
    for outcome in _outcomes(scenario, joint, gains, slope, threads, duration):
        if isinstance(outcome, Exception):
            peaks.append(math.nan if isinstance(outcome, StepTooStiffError) else math.inf)
            frequencies.append(math.nan)
            continue
        oscillation = run_oscillation(outcome, scenario)
        late = oscillation.time >= 1.0
        worst = int(np.argmax(oscillation.amplitude[late, joint]))
        peaks.append(float(oscillation.amplitude[late, joint][worst]))
        frequencies.append(float(oscillation.frequency[late, joint][worst]))
    return np.array(peaks), np.array(frequencies)


def _refused_below(tried: Array, peaks: Array, high: float) -> None:
    """Raise if a run the integrator refused lies below ``high``, where it could move the limit."""
    refused = tried[np.isnan(peaks) & (tried < high)]
    if refused.size:
        raise ConfigurationError(
            f"SMC's run at K = {refused[0]:.4g} could not be integrated (a period needed more than the "
            f"bench's step cap) below the first oscillating K = {high:.4g}, so the limit is not known. "
            "Run the study with a smaller grid's end, or the bench with [hydraulics] substeps."
        )


def stability_limit(
    joint: int = 2,
    valve_scale: float = 1.0,
    gains: Sequence[float] = tuple(np.geomspace(12.5, 400.0, 11)),
    slope: float | None = None,
    bisections: int = 4,
    threshold: float = THRESHOLD,
    threads: int | None = None,
    duration: float | None = None,
    scenario: Scenario | None = None,
) -> StabilityLimit:
    """The K at which SMC's ``joint`` enters a limit cycle on ``paper-bench``, by simulation.

    SMC keeps Table 2's gains (eq. 14) except the joint's K, stepped over ``gains`` (and its lambda,
    if ``slope`` is given), on the bench with its valves' natural frequency times ``valve_scale``.
    A run oscillates when a 1 s window of its load pressure after the first second holds more than
    ``threshold`` supply pressures in :data:`BAND`. The first oscillating K of the grid and the one
    before it are then bisected (geometrically) ``bisections`` times. ``scenario`` replaces
    ``paper-bench`` (e.g. with other sensors, :mod:`.sensing`).
    """
    scenario = with_valves(scenario or load_scenario("paper-bench"), valve_scale)
    slope = TABLE2_SLOPE[joint] if slope is None else slope
    tried = np.asarray(gains, dtype=float)
    peaks, frequencies = _peak_amplitudes(scenario, joint, tried, slope, threads, duration)
    unstable_at = np.flatnonzero(peaks > threshold)
    _refused_below(tried, peaks, float(tried[unstable_at[0]]) if unstable_at.size else math.inf)
    if unstable_at.size == 0:
        return StabilityLimit(
            joint, valve_scale, slope, float(tried[-1]), math.inf, tried, peaks, frequencies
        )
    first = int(unstable_at[0])
    low, high = (float(tried[first - 1]) if first else 0.0), float(tried[first])
    for _ in range(bisections if first else 0):
        middle = math.sqrt(low * high)
        peak, frequency = _peak_amplitudes(scenario, joint, [middle], slope, threads, duration)
        _refused_below(np.array([middle]), peak, math.inf)
        tried, peaks = np.append(tried, middle), np.append(peaks, peak)
        frequencies = np.append(frequencies, frequency)
        low, high = (middle, high) if peak[0] <= threshold else (low, middle)
    order = np.argsort(tried)
    return StabilityLimit(
        joint, valve_scale, slope, low, high, tried[order], peaks[order], frequencies[order]
    )
