"""The NNSMC's gains against SMC's stability limit of K, and a box that keeps them below it.

The NNSMC's small-signal gain on ``e' + lambda_eqv e`` is :func:`loop_gain`; :func:`limited_box`
cuts the scenario's box of eq. (41) from the limits of K (:mod:`.stability_limit`), and
:func:`boxed_comparison` runs SMC and NNSMC in those boxes after the payload.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.controllers.weights import WeightBox
from nnsmc_pin.metrics import tracking_metrics
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import execute, execute_many
from nnsmc_pin.studies.experiment import controller_run
from nnsmc_pin.studies.oscillation import run_oscillation
from nnsmc_pin.studies.scenario_edits import with_gains

Array = NDArray[np.float64]


def loop_gain(result: SimulationResult) -> Array:
    """The NNSMC's small-signal gain ``lambda2 (k1 + k2)`` on ``e' + lambda_eqv e`` [N m s/rad].

    ``d tau / d(e' + lambda_eqv e)`` at ``s = 0`` of eq. (22)-(23) with ``s`` of eq. (19), (41): what
    the SMC's K + alpha is in eq. (14) (alpha is Table 2's 0.005 there). Shape (n, nv).
    """
    return result.gains["lambda2"] * (result.gains["k1"] + result.gains["k2"])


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
