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
   below the limit, against SMC after the payload (:func:`~.gain_box.boxed_comparison`);
4. the same bench read with exact positions and with the true state instead of the encoders
   (:mod:`.sensing`, issue 26 §3): what the quantization contributes to the cycle and to the limit.

The NNSMC's law, eq. (19)-(23) with eq. (41), is ``tau = ... - k1 s - k2 tanh(s) - k3 K_o`` with
``s = lambda2 (e' + lambda_eqv e)``: its small-signal gain on ``e' + lambda_eqv e``, the SMC's K of
eq. (14), is ``lambda2 (k1 + k2)`` (:func:`~.gain_box.loop_gain`; tanh's slope is 1 at 0), not
``k1``. The page ``docs/paper/limit-cycle.md`` quotes the output.

This module is the study's entry point and its printout; the parts are :mod:`.oscillation` (the
detector), :mod:`.scenario_edits`, :mod:`.stability_limit` and :mod:`.gain_box`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.experiment import controller_run
from nnsmc_pin.studies.gain_box import (
    BoxedRow,
    boxed_comparison,
    frozen_gains_amplitude,
    loop_gain,
    nnsmc_box,
)
from nnsmc_pin.studies.oscillation import (
    LimitCycle,
    run_oscillation,
    run_oscillation_windows,
    sustained,
)
from nnsmc_pin.studies.sensing import main as sensing_main
from nnsmc_pin.studies.stability_limit import StabilityLimit, stability_limit

VALVE_SCALES = (0.5, 1.0, 2.0)
"""Factors on the servo valves' natural frequency (80 Hz on the bundled bench)."""


def nnsmc_limit_cycle(scenario: Scenario | None = None) -> tuple[SimulationResult, list[LimitCycle]]:
    """NNSMC on ``scenario`` (``paper-bench`` by default) and its sustained oscillation per joint."""
    scenario = scenario or load_scenario("paper-bench")
    result = execute(controller_run(scenario, "nnsmc"), "native")
    return result, sustained(run_oscillation(result, scenario))


class Findings(NamedTuple):
    """What :func:`limit_cycle_findings` measures (every number of ``docs/paper/limit-cycle.md``).

    Attributes:
        result: NNSMC's 20 s run on ``paper-bench``.
        cycles: Its sustained oscillation per joint, 1 s windows.
        fine: The same in 0.2 s windows (the onset to 0.05 s).
        onset_index: The sample of joint 3's onset (0.2 s windows).
        k1_bound_time: When joint 3's ``k1`` reaches its box's bound [s] (NaN: never).
        limits: SMC's K limit on joint 3 by valve scale, Table 2's lambda.
        at_onset: The limit at NNSMC's lambda_eqv at the onset (valves x1).
        at_final: The limit at NNSMC's final lambda_eqv.
        others: The limits of joints 1 and 2 (valves x1).
        crossing_time: When joint 3's loop gain first exceeds :attr:`at_onset`'s stable K [s].
        frozen: Largest amplitude of SMC with NNSMC's gains frozen at the onset, per joint.
        gain_limits: The limits the boxes are cut from, per joint.
        boxed: SMC, NNSMC and NNSMC in the two boxes after the payload.
    """

    result: SimulationResult
    cycles: list[LimitCycle]
    fine: list[LimitCycle]
    onset_index: int
    k1_bound_time: float
    limits: dict[float, StabilityLimit]
    at_onset: StabilityLimit
    at_final: StabilityLimit
    others: list[StabilityLimit]
    crossing_time: float
    frozen: np.ndarray
    gain_limits: np.ndarray
    boxed: list[BoxedRow]


def limit_cycle_findings() -> Findings:
    """Run the study (about a minute of kernel time on 2 cores)."""
    bench = load_scenario("paper-bench")
    result, cycles = nnsmc_limit_cycle(bench)
    # Short windows time the onset to 0.05 s; the 1 s windows give the frequency.
    fine = sustained(run_oscillation_windows(result, bench, window=0.2, hop=0.05))
    onset = int(np.searchsorted(result.t, fine[2].onset)) if math.isfinite(fine[2].onset) else -1
    at_bound = np.flatnonzero(result.gains["k1"][:, 2] >= nnsmc_box(bench).upper[2, 2] - 1e-9)
    limits = {scale: stability_limit(2, scale) for scale in VALVE_SCALES}
    at_onset = stability_limit(2, 1.0, slope=float(result.gains["lambda_eqv"][onset, 2]))
    at_final = stability_limit(2, 1.0, slope=float(result.gains["lambda_eqv"][-1, 2]))
    others = [stability_limit(joint, 1.0) for joint in (0, 1)]
    crossing = np.flatnonzero(loop_gain(result)[:, 2] > at_onset.stable)
    gain_limits = np.array(
        [others[0].stable, others[1].stable, min(limits[1.0].stable, at_final.stable)]
    )
    return Findings(
        result,
        cycles,
        fine,
        onset,
        float(result.t[at_bound[0]]) if at_bound.size else math.nan,
        limits,
        at_onset,
        at_final,
        others,
        float(result.t[crossing[0]]) if crossing.size else math.nan,
        frozen_gains_amplitude(result, float(result.t[onset])),
        gain_limits,
        boxed_comparison(gain_limits),
    )


def _limit_line(limit: StabilityLimit, label: str = "") -> str:
    return (
        f"  joint {limit.joint + 1}, valves x{limit.valve_scale:g}, lambda {limit.slope:.1f}{label}: "
        f"K in ({limit.stable:.1f}, {limit.unstable:.1f}], cycle at {limit.onset_frequency:.1f} Hz"
    )


def main() -> None:
    """Print the findings."""
    found = limit_cycle_findings()
    result, onset = found.result, found.onset_index
    print("NNSMC on paper-bench (torque loop), sustained oscillation of the load pressure:")
    for joint, (cycle, short) in enumerate(zip(found.cycles, found.fine, strict=True)):
        print(
            f"  joint {joint + 1}: onset {cycle.onset:.2f} s (0.2 s windows: {short.onset:.2f} s), "
            f"{cycle.frequency:.1f} Hz ({cycle.frequency_range[0]:.1f}-{cycle.frequency_range[1]:.1f}), "
            f"amplitude {cycle.amplitude:.2f} p_s"
        )
    print("NNSMC's adapted gains, joints 1-3 (at joint 3's onset / final / peak):")
    for name, values in [
        *((n, result.gains[n]) for n in ("k1", "k2", "lambda2", "lambda_eqv")),
        ("lambda2 (k1 + k2)", loop_gain(result)),
    ]:
        print(
            f"  {name}: "
            + " / ".join(str(np.round(v, 2)) for v in (values[onset], values[-1], values.max(axis=0)))
        )
    print(f"  joint 3's k1 reaches its bound at {found.k1_bound_time:.3f} s")
    print("Stability limit of SMC's K (simulated; the other gains Table 2's):")
    for limit in found.limits.values():
        print(_limit_line(limit))
    print(_limit_line(found.at_onset, " (NNSMC's at the onset)"))
    print(_limit_line(found.at_final, " (NNSMC's final)"))
    for limit in found.others:
        print(_limit_line(limit))
    print(
        f"  joint 3's lambda2 (k1 + k2) first exceeds {found.at_onset.stable:.1f} "
        f"at {found.crossing_time:.3f} s"
    )
    print(
        f"SMC with NNSMC's gains frozen at the onset: largest amplitude {np.round(found.frozen, 2)} p_s"
    )
    print(
        f"After the payload (10-20 s), boxes from the limits {np.round(found.gain_limits, 1)}, "
        "margin 0.9:"
    )
    print(
        "  controller                 RMSE j1 j2 j3 [deg]   spread over 5 starts [deg]   amplitude [p_s]"
    )
    for row in found.boxed:
        spread = " ".join(
            f"{math.degrees(lo):.3f}-{math.degrees(hi):.3f}" for lo, hi in zip(*row.spread, strict=True)
        )
        bound = "" if row.k1_bound is None else f"  k1, k2 <= {np.round(row.k1_bound, 2).tolist()}"
        print(
            f"  {row.label:26s} "
            + " ".join(f"{math.degrees(v):6.3f}" for v in row.rmse)
            + f"  {spread}  {np.round(row.amplitude, 2)}{bound}"
        )
    print("The bench read three ways (issue 26 §3):")
    sensing_main()


if __name__ == "__main__":
    main()
