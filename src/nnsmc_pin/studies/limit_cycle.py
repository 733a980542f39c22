"""Why NNSMC loses on the hydraulic bench in torque mode: its limit cycle and the stability limit of K.

Issue 17 §3. ``python -m nnsmc_pin.studies.limit_cycle`` runs, on the kernel and ``paper-bench``
(torque inner loop, the 2 kg payload at 10 s):

1. NNSMC for 20 s, and per joint the onset and the frequency of its sustained oscillation
   (:func:`nnsmc_limit_cycle`), found in sliding windows of the load pressure
   (:func:`sliding_oscillation`);
2. SMC with Table 2's gains and one joint's robust gain K of eq. (14) raised step by step, with the
   servo valves' natural frequency x0.5, x1 and x2, and the K where a limit cycle appears
   (:func:`stability_limit`): a simulation, not a linearization;
3. the NNSMC's adapted gains against that limit, and NNSMC with a box whose bound keeps its loop gain
   below the limit, against SMC after the payload (:func:`boxed_comparison`).

The NNSMC's law, eq. (19)-(23) with eq. (41), is ``tau = ... - k1 s - k2 tanh(s) - k3 K_o`` with
``s = lambda2 (e' + lambda_eqv e)``: its small-signal gain on ``e' + lambda_eqv e``, the SMC's K of
eq. (14), is ``lambda2 (k1 + k2)`` (:func:`loop_gain`; tanh's slope is 1 at 0), not ``k1``. The page
``docs/paper/limit-cycle.md`` quotes the output.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.controllers.table2 import TABLE2_ROBUST_GAIN, TABLE2_SLOPE
from nnsmc_pin.controllers.weights import WeightBox
from nnsmc_pin.metrics import tracking_metrics
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import execute, execute_many
from nnsmc_pin.studies.experiment import controller_run

Array = NDArray[np.float64]

BAND = (2.0, 100.0)
"""Frequencies [Hz] searched for an oscillation: above the reference's 0.2 Hz and its harmonics,
below half the 1 kHz sampling rate's useful range."""

THRESHOLD = 0.1
"""Amplitude of the load pressure's oscillation, in units of the supply pressure, above which a
window oscillates. SMC with Table 2's gains stays far below (see the page)."""

VALVE_SCALES = (0.5, 1.0, 2.0)
"""Factors on the servo valves' natural frequency (80 Hz on the bundled bench)."""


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


def with_valves(scenario: Scenario, valve_scale: float) -> Scenario:
    """``scenario`` with its servo valves' natural frequency times ``valve_scale``; no other change."""
    if valve_scale == 1.0:
        return scenario
    assert scenario.hydraulics is not None
    return dataclasses.replace(
        scenario, hydraulics=scenario.hydraulics.scaled(valve_bandwidth=valve_scale)
    )


def with_gains(scenario: Scenario, name: str, **gains: object) -> Scenario:
    """``scenario`` with ``gains`` added to its ``[controllers.NAME]`` table (constructor keywords)."""
    table = {**scenario.controllers.get(name, {}), **gains}
    return dataclasses.replace(scenario, controllers={**scenario.controllers, name: table})


def loop_gain(result: SimulationResult) -> Array:
    """The NNSMC's small-signal gain ``lambda2 (k1 + k2)`` on ``e' + lambda_eqv e`` [N m s/rad].

    ``d tau / d(e' + lambda_eqv e)`` at ``s = 0`` of eq. (22)-(23) with ``s`` of eq. (19), (41): what
    the SMC's K + alpha is in eq. (14) (alpha is Table 2's 0.005 there). Shape (n, nv).
    """
    return result.gains["lambda2"] * (result.gains["k1"] + result.gains["k2"])


def nnsmc_limit_cycle(scenario: Scenario | None = None) -> tuple[SimulationResult, list[LimitCycle]]:
    """NNSMC on ``scenario`` (``paper-bench`` by default) and its sustained oscillation per joint."""
    scenario = scenario or load_scenario("paper-bench")
    result = execute(controller_run(scenario, "nnsmc"), "native")
    return result, sustained(run_oscillation(result, scenario))


def _peak_amplitudes(
    scenario: Scenario,
    joint: int,
    gains: Sequence[float] | Array,
    slope: float,
    threads: int | None,
    duration: float | None,
) -> tuple[Array, Array]:
    """Per K of ``gains``: SMC's largest window amplitude of ``joint`` after 1 s, and its frequency."""
    specs = []
    for gain in gains:
        robust = np.array(TABLE2_ROBUST_GAIN)
        slopes = np.array(TABLE2_SLOPE)
        robust[joint], slopes[joint] = gain, slope
        run = with_gains(scenario, "smc", robust_gain=robust, slope=slopes)
        specs.append(controller_run(run, "smc", duration=duration))
    peaks, frequencies = [], []
    for outcome in execute_many(specs, "native", threads):
        if isinstance(outcome, Exception):  # a diverged run is past any limit
            peaks.append(math.inf)
            frequencies.append(math.nan)
            continue
        oscillation = run_oscillation(outcome, scenario)
        late = oscillation.time >= 1.0
        worst = int(np.argmax(oscillation.amplitude[late, joint]))
        peaks.append(float(oscillation.amplitude[late, joint][worst]))
        frequencies.append(float(oscillation.frequency[late, joint][worst]))
    return np.array(peaks), np.array(frequencies)


def stability_limit(
    joint: int = 2,
    valve_scale: float = 1.0,
    gains: Sequence[float] = tuple(np.geomspace(12.5, 400.0, 11)),
    slope: float | None = None,
    bisections: int = 4,
    threshold: float = THRESHOLD,
    threads: int | None = None,
    duration: float | None = None,
) -> StabilityLimit:
    """The K at which SMC's ``joint`` enters a limit cycle on ``paper-bench``, by simulation.

    SMC keeps Table 2's gains (eq. 14) except the joint's K, stepped over ``gains`` (and its lambda,
    if ``slope`` is given), on the bench with its valves' natural frequency times ``valve_scale``.
    A run oscillates when a 1 s window of its load pressure after the first second holds more than
    ``threshold`` supply pressures in :data:`BAND`. The first oscillating K of the grid and the one
    before it are then bisected (geometrically) ``bisections`` times.
    """
    scenario = with_valves(load_scenario("paper-bench"), valve_scale)
    slope = TABLE2_SLOPE[joint] if slope is None else slope
    tried = np.asarray(gains, dtype=float)
    peaks, frequencies = _peak_amplitudes(scenario, joint, tried, slope, threads, duration)
    unstable_at = np.flatnonzero(peaks > threshold)
    if unstable_at.size == 0:
        return StabilityLimit(
            joint, valve_scale, slope, float(tried[-1]), math.inf, tried, peaks, frequencies
        )
    first = int(unstable_at[0])
    low, high = (float(tried[first - 1]) if first else 0.0), float(tried[first])
    for _ in range(bisections if first else 0):
        middle = math.sqrt(low * high)
        peak, frequency = _peak_amplitudes(scenario, joint, [middle], slope, threads, duration)
        tried, peaks = np.append(tried, middle), np.append(peaks, peak)
        frequencies = np.append(frequencies, frequency)
        low, high = (middle, high) if peak[0] <= threshold else (low, middle)
    order = np.argsort(tried)
    return StabilityLimit(
        joint, valve_scale, slope, low, high, tried[order], peaks[order], frequencies[order]
    )


def nnsmc_box(scenario: Scenario) -> WeightBox:
    """The NNSMC's box of ``scenario``'s ``[controllers.nnsmc.box]`` (``paper-bench`` has one)."""
    box = scenario.controllers["nnsmc"]["box"]
    return box if isinstance(box, WeightBox) else WeightBox(box["lower"], box["upper"])


def limited_box(
    scenario: Scenario, gain_limits: Array, margin: float = 0.9, on_loop_gain: bool = True
) -> WeightBox:
    """The scenario's NNSMC box with the gains' upper bounds cut from the limits of K.

    With ``on_loop_gain``, k1's and k2's bounds shrink by one factor per joint until
    ``lambda2_max (k1_max + k2_max) <= margin * limit``: the :func:`loop_gain`, which is what the
    limit measures, cannot cross it. Without, only ``k1 <= margin * limit`` (lambda2 and k2 keep
    their bounds), the naive reading of "a box from the limit". Bounds are only ever lowered; a
    joint whose limit is inf keeps its box.
    """
    box = nnsmc_box(scenario)
    upper = box.upper.copy()
    limits = margin * np.asarray(gain_limits, dtype=float)
    finite = np.isfinite(limits)
    if on_loop_gain:
        factor = np.minimum(1.0, limits / (upper[1] * (upper[2] + upper[3])))
        upper[2:4] *= np.where(finite, factor, 1.0)
    else:
        upper[2] = np.minimum(upper[2], np.where(finite, limits, upper[2]))
    return WeightBox(np.minimum(box.lower, upper), upper)


class BoxedRow(NamedTuple):
    """A controller after the payload (10-20 s) on ``paper-bench``.

    Attributes:
        label: The controller and its box.
        rmse: RMSE per joint [rad], the unperturbed run.
        spread: ``(lowest, highest)`` RMSE per joint [rad] over starts moved by ``k 1e-9`` rad.
        k1_bound: The box's upper bounds of k1 [N m s/rad] and k2 [N m], shape (2, nv); None for SMC.
        amplitude: Median window amplitude of the load pressure after 10 s [supply pressures].
    """

    label: str
    rmse: Array
    spread: tuple[Array, Array]
    k1_bound: Array | None
    amplitude: Array


def boxed_comparison(
    gain_limits: Array, margin: float = 0.9, starts: int = 4, threads: int | None = None
) -> list[BoxedRow]:
    """SMC, NNSMC, and NNSMC in the two :func:`limited_box` boxes, after the payload.

    Each controller also runs from ``starts`` starts moved by ``k 1e-9`` rad (``k = 1 ..``), as the
    results page's spread. Only the controllers' options change; the plant is the bench's.
    """
    bench = load_scenario("paper-bench")
    boxes = {
        "nnsmc, loop gain < limit": limited_box(bench, gain_limits, margin, on_loop_gain=True),
        "nnsmc, k1 < limit": limited_box(bench, gain_limits, margin, on_loop_gain=False),
    }
    runs: dict[str, tuple[Scenario, str, WeightBox | None]] = {
        "smc": (bench, "smc", None),
        "nnsmc": (bench, "nnsmc", None),
        **{label: (with_gains(bench, "nnsmc", box=box), "nnsmc", box) for label, box in boxes.items()},
    }
    specs = []
    for scenario, name, _ in runs.values():
        for k in range(starts + 1):  # a controller object per run: it holds the adapted state
            spec = controller_run(scenario, name)
            specs.append(dataclasses.replace(spec, q0=spec.q0 + k * 1e-9))
    outcomes = execute_many(specs, "native", threads)
    window = bench.windows["after"] if bench.windows else (10.0, math.inf)
    rows = []
    for index, (label, (_, name, box)) in enumerate(runs.items()):
        group = outcomes[index * (starts + 1) : (index + 1) * (starts + 1)]
        rmse = np.array(
            [
                np.full(3, np.nan) if isinstance(r, Exception) else tracking_metrics(r, *window).rmse
                for r in group
            ]
        )
        first = group[0]
        amplitude = np.full(3, np.nan)
        if not isinstance(first, Exception):
            oscillation = run_oscillation(first, bench)
            amplitude = np.median(oscillation.amplitude[oscillation.time >= window[0]], axis=0)
        bound = None if box is None else box.upper[2:4]
        rows.append(BoxedRow(label, rmse[0], (rmse.min(axis=0), rmse.max(axis=0)), bound, amplitude))
    return rows


def frozen_gains_amplitude(result: SimulationResult, time: float, threads: int | None = None) -> Array:
    """Largest window amplitude after 1 s of SMC with the NNSMC's weights of ``time`` frozen.

    ``K = lambda2 k1``, ``alpha = lambda2 k2``, ``lambda = lambda_eqv``: eq. (14) with the same
    small-signal gains as eq. (22)-(23) (the offset ``k3`` is left out). Shape (nv,) [supply pressures].
    """
    bench = load_scenario("paper-bench")
    k = int(np.searchsorted(result.t, time))
    w = {name: values[k] for name, values in result.gains.items()}
    run = with_gains(
        bench,
        "smc",
        robust_gain=w["lambda2"] * w["k1"],
        switching_gain=w["lambda2"] * w["k2"],
        slope=w["lambda_eqv"],
    )
    oscillation = run_oscillation(execute(controller_run(run, "smc"), "native"), bench)
    return np.asarray(oscillation.amplitude[oscillation.time >= 1.0].max(axis=0))


def _limit_line(limit: StabilityLimit, label: str = "") -> str:
    return (
        f"  joint {limit.joint + 1}, valves x{limit.valve_scale:g}, lambda {limit.slope:.1f}{label}: "
        f"K in ({limit.stable:.1f}, {limit.unstable:.1f}], cycle at {limit.onset_frequency:.1f} Hz"
    )


def main() -> None:
    """Print the findings."""
    bench = load_scenario("paper-bench")
    result, cycles = nnsmc_limit_cycle(bench)
    # Short windows time the onset to 0.05 s; the 1 s windows above give the frequency.
    fine = sustained(run_oscillation_windows(result, bench, window=0.2, hop=0.05))
    print("NNSMC on paper-bench (torque loop), sustained oscillation of the load pressure:")
    for joint, (cycle, short) in enumerate(zip(cycles, fine, strict=True)):
        print(
            f"  joint {joint + 1}: onset {cycle.onset:.2f} s (0.2 s windows: {short.onset:.2f} s), "
            f"{cycle.frequency:.1f} Hz ({cycle.frequency_range[0]:.1f}-{cycle.frequency_range[1]:.1f}), "
            f"amplitude {cycle.amplitude:.2f} p_s"
        )
    gain = loop_gain(result)
    onset = int(np.searchsorted(result.t, fine[2].onset)) if math.isfinite(fine[2].onset) else -1
    print("NNSMC's adapted gains, joints 1-3 (at joint 3's onset / final / peak):")
    for name, values in [
        *((n, result.gains[n]) for n in ("k1", "k2", "lambda2", "lambda_eqv")),
        ("lambda2 (k1 + k2)", gain),
    ]:
        print(
            f"  {name}: "
            + " / ".join(str(np.round(v, 2)) for v in (values[onset], values[-1], values.max(axis=0)))
        )
    at_bound = np.flatnonzero(result.gains["k1"][:, 2] >= nnsmc_box(bench).upper[2, 2] - 1e-9)
    if at_bound.size:
        print(f"  joint 3's k1 reaches its bound at {result.t[at_bound[0]]:.3f} s")
    print("Stability limit of SMC's K (simulated; the other gains Table 2's):")
    limits = {scale: stability_limit(2, scale) for scale in VALVE_SCALES}
    for limit in limits.values():
        print(_limit_line(limit))
    at_onset = stability_limit(2, 1.0, slope=float(result.gains["lambda_eqv"][onset, 2]))
    at_nnsmc = stability_limit(2, 1.0, slope=float(result.gains["lambda_eqv"][-1, 2]))
    print(_limit_line(at_onset, " (NNSMC's at the onset)"))
    print(_limit_line(at_nnsmc, " (NNSMC's final)"))
    others = [stability_limit(joint, 1.0) for joint in (0, 1)]
    for limit in others:
        print(_limit_line(limit))
    crossing = np.flatnonzero(gain[:, 2] > at_onset.stable)
    if crossing.size:
        print(
            f"  joint 3's lambda2 (k1 + k2) first exceeds {at_onset.stable:.1f} "
            f"at {result.t[crossing[0]]:.3f} s"
        )
    frozen = frozen_gains_amplitude(result, float(result.t[onset]))
    print(f"SMC with NNSMC's gains frozen at the onset: largest amplitude {np.round(frozen, 2)} p_s")
    gain_limits = np.array(
        [others[0].stable, others[1].stable, min(limits[1.0].stable, at_nnsmc.stable)]
    )
    print(f"After the payload (10-20 s), boxes from the limits {np.round(gain_limits, 1)}, margin 0.9:")
    print(
        "  controller                 RMSE j1 j2 j3 [deg]   spread over 5 starts [deg]   amplitude [p_s]"
    )
    for row in boxed_comparison(gain_limits):
        spread = " ".join(
            f"{math.degrees(lo):.3f}-{math.degrees(hi):.3f}" for lo, hi in zip(*row.spread, strict=True)
        )
        bound = "" if row.k1_bound is None else f"  k1, k2 <= {np.round(row.k1_bound, 2).tolist()}"
        print(
            f"  {row.label:26s} "
            + " ".join(f"{math.degrees(v):6.3f}" for v in row.rmse)
            + f"  {spread}  {np.round(row.amplitude, 2)}{bound}"
        )


if __name__ == "__main__":
    main()
