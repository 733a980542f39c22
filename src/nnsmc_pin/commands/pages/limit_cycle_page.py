"""The numbers of ``docs/paper/limit-cycle.md``: :mod:`nnsmc_pin.studies.limit_cycle`'s findings.

Every run is ``paper-bench`` (torque loop, payload at 10 s, 20 s) on the kernel with the generated
dynamics, as ``python -m nnsmc_pin.studies.limit_cycle`` prints them.
"""

from __future__ import annotations

import math

import numpy as np

from nnsmc_pin.commands.pages import Section
from nnsmc_pin.commands.pages.numbers import Item, Quote, Table
from nnsmc_pin.controllers.table2 import TABLE2_ROBUST_GAIN

SOURCE = "python -m nnsmc_pin.studies.limit_cycle: paper-bench, torque loop, kernel, generated dynamics"


def _g(value: float, digits: int = 2) -> str:
    """``value`` rounded to ``digits`` decimals, without trailing zeros (16.30 -> 16.3)."""
    return f"{round(value, digits):g}"


def _gain(value: float) -> str:
    """A gain [N m s/rad] as the page prints it: one decimal below 100 (21.0), none above (289)."""
    return f"{value:.1f}" if value < 100 else f"{value:.0f}"


def _interval(limit) -> str:
    return f"{_gain(limit.stable)}-{_gain(limit.unstable)}"


def _deg(values) -> list[str]:
    return [f"{math.degrees(v):.3f}" for v in values]


def _spread(row) -> str:
    low, high = (_deg(v) for v in row.spread)
    if low == high and low == _deg(row.rmse):
        return "no spread"
    return " / ".join(lo if lo == hi else f"{lo}-{hi}" for lo, hi in zip(low, high, strict=True))


def study() -> list[Item]:
    """The cycle, the limits of K, the gains and the boxes."""
    from nnsmc_pin.studies.limit_cycle import limit_cycle_findings

    found = limit_cycle_findings()
    gains, onset = found.result.gains, found.onset_index
    cycle_rows = tuple(
        (
            str(j + 1),
            (
                f"{_g(c.onset)} / {_g(f.onset)} s",
                f"{c.frequency:.1f} Hz ({c.frequency_range[0]:.1f}-{c.frequency_range[1]:.1f})",
                f"{c.amplitude:.2f} `p_s`",
            ),
        )
        for j, (c, f) in enumerate(zip(found.cycles, found.fine, strict=True))
    )
    limits = found.limits
    named = {
        **{f"x{s:g} ({80 * s:g} Hz)": limits[s] for s in (0.5, 1.0, 2.0)},
        "x1, NNSMC's lambda at the onset": found.at_onset,
        "x1, NNSMC's final lambda": found.at_final,
        "x1, joint 1": found.others[0],
        "x1, joint 2": found.others[1],
    }
    limit_rows = tuple(
        (label, (f"{limit.slope:.3g}", _interval(limit), f"{limit.onset_frequency:.1f} Hz"))
        for label, limit in named.items()
    )
    at = {name: gains[name][:, 2] for name in ("k1", "k2", "lambda2", "lambda_eqv")}
    loop = gains["lambda2"][:, 2] * (gains["k1"][:, 2] + gains["k2"][:, 2])

    def three(values) -> tuple[str, str, str]:
        return tuple(f"{v:.3g}" for v in (values[onset], values[-1], values.max()))  # type: ignore[return-value]

    t_onset = float(found.result.t[onset])
    labels = {
        "smc": "SMC (Table 2)",
        "nnsmc": "NNSMC (bench box)",
        "nnsmc, loop gain < limit": "lambda2_max (k1 + k2) <= 0.9 limit",
        "nnsmc, k1 < limit": "k1 <= 0.9 limit",
    }
    box_rows = []
    for row in found.boxed:
        amplitude = (
            "none"
            if np.all(row.amplitude < 0.1)
            else " / ".join(f"{a:.2f}" for a in row.amplitude) + " `p_s`"
        )
        box_rows.append((labels[row.label], (*_deg(row.rmse), _spread(row), amplitude)))
    rows = {row.label: row for row in found.boxed}
    smc, loop_box, naive = rows["smc"], rows["nnsmc, loop gain < limit"], rows["nnsmc, k1 < limit"]
    table2 = np.array(TABLE2_ROBUST_GAIN)
    return [
        Table("| joint | onset", cycle_rows, source=SOURCE),
        Table("| valves | lambda |", limit_rows, source=SOURCE),
        Table("| controller | j1 |", tuple(box_rows), after="## Does a box", source=SOURCE),
        Quote(
            "sits {}x below the limit on joint 1 and {}x below it on joint 3",
            (f"{found.others[0].stable / table2[0]:.1f}", f"{limits[1.0].stable / table2[2]:.1f}"),
            source=SOURCE,
        ),
        Quote(
            "(at the onset, {} s / at the end / peak): `k1` {} / {} / {}, `k2` {} / {} / {}, "
            "`lambda2` {} / {} / {}, `lambda_eqv` {} / {} / {}. So `lambda2 (k1 + k2)` is {} / {} / {}.",
            (
                _g(t_onset),
                *three(at["k1"]),
                *three(at["k2"]),
                *three(at["lambda2"]),
                *three(at["lambda_eqv"]),
                *three(loop),
            ),
            source=SOURCE,
        ),
        Quote(
            "crosses the limit at its slope ({}) at {} s",
            (_g(found.at_onset.stable, 1), _g(found.crossing_time, 1)),
            source=SOURCE,
        ),
        Quote(
            "then takes `k1` from {} to its bound of {} by {} s",
            (_g(at["k1"][onset], 1), _g(at["k1"].max(), 1), _g(found.k1_bound_time)),
            source=SOURCE,
        ),
        Quote("also oscillates ({} `p_s` on joint 3)", (f"{found.frozen[2]:.1f}",), source=SOURCE),
        Quote(
            "It is reached {} s after the onset and is {}x the limit",
            (_g(found.k1_bound_time - t_onset), f"{loop.max() / found.at_onset.stable:.0f}"),
            source=SOURCE,
        ),
        Quote(
            "margin 0.9, limits {} / {} / {}",
            tuple(_gain(v) for v in found.gain_limits),
            source=SOURCE,
        ),
        Quote(
            "Its bounds are `k1` {} / {} / {} and `k2` {} / {} / {}",
            tuple(f"{v:.3g}" for v in np.asarray(loop_box.k1_bound).ravel()),
            source=SOURCE,
        ),
        Quote(
            "The second cuts `k1` to {} / {} / {}",
            tuple(f"{v:.3g}" for v in np.asarray(naive.k1_bound)[0]),
            source=SOURCE,
        ),
        Quote(
            "by {}x and {}x in the unperturbed runs, and by {}x and {}x at the naive box's worst",
            (
                f"{smc.rmse[1] / loop_box.rmse[1]:.0f}",
                f"{smc.rmse[2] / loop_box.rmse[2]:.0f}",
                f"{smc.spread[0][1] / naive.spread[1][1]:.1f}",
                f"{smc.spread[0][2] / naive.spread[1][2]:.1f}",
            ),
            source=SOURCE,
        ),
        Quote(
            "makes NNSMC {}x worse than SMC ({} against {} deg)",
            (f"{loop_box.rmse[0] / smc.rmse[0]:.1f}", *_deg([loop_box.rmse[0], smc.rmse[0]])),
            source=SOURCE,
        ),
        Quote(
            "ties SMC at best ({}-{} against {} deg)",
            (*_deg([naive.spread[0][0], naive.spread[1][0]]), _deg([smc.rmse[0]])[0]),
            source=SOURCE,
        ),
    ]


def sensing() -> list[Item]:
    """The bench read by the encoders, by exact positions and by the true state (issue 26 §3)."""
    from nnsmc_pin.studies.sensing import SENSING, sensing_case

    rows = []
    for way in SENSING:
        case = sensing_case(way)
        onsets = " / ".join("none" if math.isnan(c.onset) else f"{_g(c.onset)} s" for c in case.cycles)
        limits = " / ".join(_interval(case.limits[s]) for s in (0.5, 1.0, 2.0))
        rows.append((way, (onsets, " / ".join(_deg(case.nnsmc)), " / ".join(_deg(case.smc)), limits)))
    return [
        Table("| the controller reads |", tuple(rows), source=SOURCE.replace("limit_cycle", "sensing"))
    ]


SECTIONS = {"study": Section(study, long=True), "sensing": Section(sensing, long=True)}
"""The page's sections."""
