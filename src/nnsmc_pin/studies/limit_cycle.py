"""Why NNSMC loses on the hydraulic bench in torque mode: its limit cycle and the stability limit of K.

Issue 17 §3. ``python -m nnsmc_pin.studies.limit_cycle`` runs, on the kernel and ``paper-bench``
(torque inner loop, the 2 kg payload at 10 s):

1. NNSMC for 20 s, and per joint the onset and the frequency of its sustained oscillation
   (:func:`nnsmc_limit_cycle`), found in sliding windows of the load pressure
   (:func:`~.oscillation.sliding_oscillation`);
2. SMC with Table 2's gains and one joint's robust gain K of eq. (14) raised step by step, with the
   servo valves' natural frequency x0.5, x1 and x2, and the K where a limit cycle appears
   (:func:`~.stability_limit.stability_limit`): a simulation, not a linearization;
3. the NNSMC's adapted gains against that limit, and NNSMC with a box whose bound keeps its loop gain
   below the limit, against SMC after the payload (:func:`~.gain_box.boxed_comparison`).

The NNSMC's law, eq. (19)-(23) with eq. (41), is ``tau = ... - k1 s - k2 tanh(s) - k3 K_o`` with
``s = lambda2 (e' + lambda_eqv e)``: its small-signal gain on ``e' + lambda_eqv e``, the SMC's K of
eq. (14), is ``lambda2 (k1 + k2)`` (:func:`~.gain_box.loop_gain`; tanh's slope is 1 at 0), not
``k1``. The page ``docs/paper/limit-cycle.md`` quotes the output.

This module is the study's entry point and its printout; the parts are :mod:`.oscillation` (the
detector), :mod:`.scenario_edits`, :mod:`.stability_limit` and :mod:`.gain_box`.
"""

from __future__ import annotations

import math

import numpy as np

from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.experiment import controller_run
from nnsmc_pin.studies.gain_box import boxed_comparison, frozen_gains_amplitude, loop_gain, nnsmc_box
from nnsmc_pin.studies.oscillation import (
    LimitCycle,
    run_oscillation,
    run_oscillation_windows,
    sustained,
)
from nnsmc_pin.studies.stability_limit import StabilityLimit, stability_limit

VALVE_SCALES = (0.5, 1.0, 2.0)
"""Factors on the servo valves' natural frequency (80 Hz on the bundled bench)."""


def nnsmc_limit_cycle(scenario: Scenario | None = None) -> tuple[SimulationResult, list[LimitCycle]]:
    """NNSMC on ``scenario`` (``paper-bench`` by default) and its sustained oscillation per joint."""
    scenario = scenario or load_scenario("paper-bench")
    result = execute(controller_run(scenario, "nnsmc"), "native")
    return result, sustained(run_oscillation(result, scenario))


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
