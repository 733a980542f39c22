"""A limit cycle found in a run: the band-limited oscillation of a signal in sliding windows.

The detector of the limit-cycle study (:mod:`.limit_cycle`): :func:`sliding_oscillation` gives each
window's dominant frequency and amplitude, :func:`sustained` the oscillation that lasts to the end
of the run, and :func:`run_oscillation` applies them to a bench run's load pressures.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.scenario.scenario import Scenario
from nnsmc_pin.simulation.result import SimulationResult

Array = NDArray[np.float64]

BAND = (2.0, 100.0)
"""Frequencies [Hz] searched for an oscillation: above the reference's 0.2 Hz and its harmonics,
below half the 1 kHz sampling rate's useful range."""

THRESHOLD = 0.1
"""Amplitude of the load pressure's oscillation, in units of the supply pressure, above which a
window oscillates. SMC with Table 2's gains stays far below (see the page)."""


class Oscillation(NamedTuple):
    """The band-limited content of a signal in sliding windows.

    Attributes:
        time: Each window's start [s]. Shape (w,).
        frequency: Dominant frequency in :data:`BAND` [Hz]. Shape (w, nv).
        amplitude: ``sqrt(2)`` times the RMS of the band's content, in the signal's unit: a
            sine's amplitude. Shape (w, nv).
    """

    time: Array
    frequency: Array
    amplitude: Array


class LimitCycle(NamedTuple):
    """A joint's sustained oscillation in a run.

    Attributes:
        onset: Start [s] of the first window from which every later window oscillates; NaN if none.
        frequency: Median dominant frequency [Hz] over those windows; NaN if none.
        frequency_range: ``(lowest, highest)`` dominant frequency [Hz] over those windows.
        amplitude: Median amplitude over those windows [supply pressures].
    """

    onset: float
    frequency: float
    frequency_range: tuple[float, float]
    amplitude: float


def sliding_oscillation(
    signal: Array, dt: float, window: float = 1.0, hop: float = 0.25, band: tuple[float, float] = BAND
) -> Oscillation:
    """Dominant frequency and amplitude of ``signal`` in windows of ``window`` [s] every ``hop`` [s].

    Each window loses its quadratic trend (the reference's slow motion), is Hann-weighted, and its
    spectrum's peak in ``band`` is refined by a parabola through the log magnitudes.

    Args:
        signal: Samples every ``dt`` [s]. Shape (n,) or (n, nv).
        dt: Sampling period [s].
        window: Window length [s].
        hop: Step between windows [s].
        band: ``(low, high)`` frequencies searched [Hz].
    """
    x = np.asarray(signal, dtype=float)
    x = x[:, None] if x.ndim == 1 else x
    size, step = round(window / dt), round(hop / dt)
    starts = np.arange(0, x.shape[0] - size + 1, step)
    taper = np.hanning(size)
    frequencies = np.fft.rfftfreq(size, dt)
    inside = (frequencies >= band[0]) & (frequencies <= band[1])
    axis = np.arange(size) / size
    basis = np.vander(axis, 3)
    frequency = np.empty((starts.size, x.shape[1]))
    amplitude = np.empty_like(frequency)
    for row, start in enumerate(starts):
        segment = x[start : start + size]
        segment = segment - basis @ np.linalg.lstsq(basis, segment, rcond=None)[0]
        spectrum = np.abs(np.fft.rfft(segment * taper[:, None], axis=0))
        # Parseval with the Hann window's power gain 3/8: the band's RMS, times sqrt(2).
        power = np.sum(spectrum[inside] ** 2, axis=0) * 2.0 / (size**2 * 0.375)
        amplitude[row] = np.sqrt(2.0 * power)
        masked = np.where(inside[:, None], spectrum, 0.0)
        peak = np.argmax(masked, axis=0)
        for joint, k in enumerate(peak):
            shift = 0.0
            if 0 < k < size // 2:
                a, b, c = np.log(spectrum[k - 1 : k + 2, joint] + 1e-300)
                shift = 0.5 * (a - c) / (a - 2 * b + c) if a - 2 * b + c < 0 else 0.0
            frequency[row, joint] = (k + shift) / (size * dt)
    return Oscillation(starts * dt, frequency, amplitude)


def sustained(oscillation: Oscillation, threshold: float = THRESHOLD) -> list[LimitCycle]:
    """Per joint, the oscillation that lasts to the end of the run: every window above ``threshold``."""
    cycles = []
    for joint in range(oscillation.amplitude.shape[1]):
        above = oscillation.amplitude[:, joint] > threshold
        if not above[-1]:
            cycles.append(LimitCycle(math.nan, math.nan, (math.nan, math.nan), math.nan))
            continue
        first = above.size - int(np.argmin(above[::-1])) if not above.all() else 0
        frequency = oscillation.frequency[first:, joint]
        cycles.append(
            LimitCycle(
                float(oscillation.time[first]),
                float(np.median(frequency)),
                (float(frequency.min()), float(frequency.max())),
                float(np.median(oscillation.amplitude[first:, joint])),
            )
        )
    return cycles


def load_pressure(result: SimulationResult, supply_pressure: float) -> Array:
    """``(p_a - p_b) / p_s`` [-] per actuator, +-1 with its chambers on opposite rails. Shape (n, nv)."""
    return (result.signals["p_a"] - result.signals["p_b"]) / supply_pressure


def supply_pressure(scenario: Scenario) -> float:
    """The bench's nominal supply pressure [Pa]."""
    assert scenario.hydraulics is not None, "a hydraulic scenario, e.g. paper-bench"
    return float(scenario.hydraulics.fluid.supply_pressure)


def run_oscillation(result: SimulationResult, scenario: Scenario) -> Oscillation:
    """The sliding oscillation of ``result``'s load pressures in 1 s windows, in supply pressures."""
    return run_oscillation_windows(result, scenario)


def run_oscillation_windows(
    result: SimulationResult, scenario: Scenario, window: float = 1.0, hop: float = 0.25
) -> Oscillation:
    """:func:`sliding_oscillation` of ``result``'s load pressures [supply pressures]."""
    dt = float(result.t[1] - result.t[0])
    return sliding_oscillation(load_pressure(result, supply_pressure(scenario)), dt, window, hop)
