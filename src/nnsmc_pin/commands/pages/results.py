"""The numbers of ``docs/paper/results.md``, each from the run that prints it.

Every run is on the engine and the dynamics a user gets by default (``engine="auto"``: the kernel;
the generated dynamics), but where a section says otherwise. A section is a function returning the
page's items (:mod:`.numbers`); the long ones are cached by :data:`SECTIONS`' caller.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
from collections import defaultdict
from collections.abc import Sequence

import numpy as np

from nnsmc_pin.commands.pages import Section
from nnsmc_pin.commands.pages.numbers import Item, Quote, Table
from nnsmc_pin.metrics import tracking_metrics
from nnsmc_pin.metrics.window_selection import metric_windows
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.studies.experiment import run_comparison

PAPER_TABLE = ("pd", "pdg", "smc", "nnsmc", "slotine_li", "asmc", "nnsmc_fd", "nnsmc_auto")
"""The controllers of the paper's comparison table, in its order."""

TWISTING = ("smc", "nnsmc", "super_twisting")
"""The super-twisting table's controllers."""

SATURATED = ("pdg", "smc", "nnsmc", "slotine_li", "asmc")
"""The saturation table's controllers."""


def deg4(values: Sequence[float]) -> tuple[str, ...]:
    """RMSEs [rad] as the tables print them: [deg] to 4 decimals."""
    return tuple(f"{math.degrees(v):.4f}" for v in values)


def _after(result: SimulationResult, scenario: Scenario):
    window = metric_windows(result, windows=scenario.windows)["after"]
    return tracking_metrics(result, *window)


def _rmse_table(
    scenario: Scenario, results: dict[str, SimulationResult], header: str, after: str, source: str
) -> Table:
    rows = tuple((name, deg4(_after(r, scenario).rmse)) for name, r in results.items())
    return Table(header, rows, after=after, source=source)


def _g4(values: Sequence[float]) -> str:
    return " / ".join(f"{v:.4g}" for v in values)


def twisting_rows(
    scenario: Scenario, results: dict[str, SimulationResult], names: Sequence[str] = TWISTING
) -> Table:
    """The super-twisting table's rows of one scenario: RMSE, chattering and TV after the payload."""
    rows = []
    for name in names:
        m = _after(results[name], scenario)
        rows.append(
            (f"{scenario.name} {name}", (" / ".join(deg4(m.rmse)), _g4(m.chattering), _g4(m.tv)))
        )
    return Table(
        "| scenario | controller |",
        tuple(rows),
        after="## Super-twisting",
        keys=2,
        source=f"compare on {scenario.name}, native engine, generated dynamics",
    )


def paper_sim() -> list[Item]:
    """The paper's comparison on ``paper-sim`` (40 s, the default engine and dynamics)."""
    scenario = load_scenario("paper-sim")
    results = run_comparison(scenario, PAPER_TABLE)
    source = "compare on paper-sim, 40 s, native engine, generated dynamics"
    # SMC's chattering index by Pinocchio's generic calls instead of the generated dynamics.
    pinocchio = dataclasses.replace(scenario, dynamics="pinocchio")
    smc_pin = _after(run_comparison(pinocchio, ["smc"])["smc"], scenario).chattering[0]
    smc_gen = _after(results["smc"], scenario).chattering[0]
    return [
        _rmse_table(scenario, results, "| controller | joint 1 |", "## The paper's comparison", source),
        twisting_rows(scenario, results, ("smc", "nnsmc")),
        Quote(
            "moves the index by {} % on joint 1 ({} with",
            (f"{100 * abs(smc_gen - smc_pin) / smc_pin:.2f}", f"{smc_pin:.4g}"),
            source=source + "; and with dynamics = 'pinocchio'",
        ),
    ]


def paper_sim_twisting() -> list[Item]:
    """The super-twisting SMC on ``paper-sim`` (40 s of small Dormand-Prince steps) and its ratios."""
    scenario = load_scenario("paper-sim")
    results = run_comparison(scenario, TWISTING)
    result = results["super_twisting"]
    after = result.t >= metric_windows(result, windows=scenario.windows)["after"][0]
    error = np.abs(result.q - result.q_ref)[after]
    rms = np.sqrt(np.mean(error**2, axis=0))
    return [
        twisting_rows(scenario, results, ("super_twisting",)),
        Quote(
            "holds the errors at {}-{}e-7 rad",
            (f"{rms.min() / 1e-7:.0f}", f"{rms.max() / 1e-7:.0f}"),
            source="compare on paper-sim, kernel, generated dynamics: RMSE per joint after the payload",
        ),
        *twisting_ratios(
            [
                scenario_rows(results, scenario),
                scenario_rows(
                    run_comparison(load_scenario("paper-exp"), TWISTING), load_scenario("paper-exp")
                ),
            ]
        ),
    ]


def scenario_rows(results: dict[str, SimulationResult], scenario: Scenario) -> dict[str, np.ndarray]:
    """Chattering and TV after the payload by controller: ``{name: array (2, nv)}``."""
    return {
        name: np.array([_after(r, scenario).chattering, _after(r, scenario).tv])
        for name, r in results.items()
    }


def paper_exp() -> list[Item]:
    """``paper-exp``'s table and its super-twisting rows (20 s, 1 kHz sampled)."""
    scenario = load_scenario("paper-exp")
    results = run_comparison(scenario, ["smc", "nnsmc", "slotine_li", "super_twisting"])
    source = "compare on paper-exp, 20 s, native engine, generated dynamics"
    return [
        _rmse_table(
            scenario,
            {n: results[n] for n in ("smc", "nnsmc", "slotine_li")},
            "| after the payload [deg] |",
            "## `paper-exp`",
            source,
        ),
        twisting_rows(scenario, results),
    ]


def paper_bench() -> list[Item]:
    """The super-twisting rows of ``paper-bench`` (20 s, torque loop) and the ratios of the text."""
    scenario = load_scenario("paper-bench")
    results = run_comparison(scenario, list(TWISTING))
    source = "compare on paper-bench, 20 s, torque loop, native engine, generated dynamics"
    smc, st = (_after(results[n], scenario) for n in ("smc", "super_twisting"))
    ratio = st.chattering / smc.chattering
    before = metric_windows(results["smc"], windows=scenario.windows)["before"]
    early = [tracking_metrics(results[n], *before).rmse[0] for n in ("super_twisting", "smc")]
    return [
        twisting_rows(scenario, results),
        Quote(
            "it chatters only {}-{} times more than SMC",
            (f"{ratio.min():.2f}", f"{ratio.max():.2f}"),
            source=source,
        ),
        Quote(
            "tracks joint 1 {} times worse than SMC ({} against {} deg)",
            (f"{early[0] / early[1]:.0f}", *(f"{math.degrees(v):.4f}" for v in early)),
            source=source + ", before the payload (0-10 s)",
        ),
    ]


def twisting_ratios(plants: Sequence[dict[str, np.ndarray]]) -> list[Item]:
    """Super-twisting's chattering and TV over SMC's on the torque-source plants (every joint)."""
    ratio = np.concatenate([p["super_twisting"] / p["smc"] for p in plants], axis=1)
    c, v = ratio
    source = "the super-twisting table's paper-sim and paper-exp rows"
    return [
        Quote(
            "its torque chatters {}-{} times more than eq. (14)'s",
            (f"{c.min():.1f}", f"{c.max():.0f}"),
            source=source,
        ),
        Quote(
            "its chattering index is {}-{} times SMC's",
            (f"{c.min():.1f}", f"{c.max():.0f}"),
            source=source,
        ),
        Quote("and its TV {}-{} times", (f"{v.min():.1f}", f"{v.max():.0f}"), source=source),
    ]


def ramp_waypoints() -> list[Item]:
    """``ramp-waypoints``' table after the ramp and the largest command of its runs."""
    scenario = load_scenario("ramp-waypoints")
    results = run_comparison(scenario, list(PAPER_TABLE))
    source = "compare on ramp-waypoints, native engine, generated dynamics"
    peak = {name: np.abs(r.tau_cmd).max(axis=0) for name, r in results.items()}
    name = max(peak, key=lambda n: peak[n].max())
    return [
        _rmse_table(scenario, results, "| controller | joint 1 |", "## `ramp-waypoints`", source),
        Quote("(peak command {} N m,", (f"{peak[name].max():.0f}",), source=source),
    ]


def saturation() -> list[Item]:
    """6 s of ``paper-exp`` with joint 2's drive limited to 43.5 N m, against no limit."""
    limit = 43.5
    scenario = dataclasses.replace(
        load_scenario("paper-exp"), duration=6.0, torque_limit=np.array([500.0, limit, 500.0])
    )
    limited = run_comparison(scenario, list(SATURATED))
    free = run_comparison(dataclasses.replace(scenario, torque_limit=None), list(SATURATED))
    source = "paper-exp, 6 s, joint 2 limited to 43.5 N m, native engine, generated dynamics"
    rows, ratios = [], {}
    for name in SATURATED:
        with_limit, without = tracking_metrics(limited[name]), tracking_metrics(free[name])
        ratios[name] = with_limit.rmse[1] / without.rmse[1]
        rows.append(
            (
                name,
                (
                    *deg4([without.rmse[1], with_limit.rmse[1]]),
                    f"{100 * with_limit.saturation[1]:.1f} %",
                ),
            )
        )
    stiff = [ratios[n] for n in ("smc", "slotine_li", "asmc")]
    return [
        Table("| controller | without limit |", tuple(rows), source=source),
        Quote(
            "on the saturated joint ({}-{}x); PD with gravity loses {}x and the NNSMC",
            (f"{min(stiff):.0f}", f"{max(stiff):.0f}", f"{ratios['pdg']:.1f}"),
            source=source,
        ),
        Quote("here, {}x: their", (f"{ratios['nnsmc']:.1f}",), source=source),
    ]


def sweep_paper() -> list[Item]:
    """``nnsmc-pin sweep sweep-paper``'s summary: 324 runs of 5 s, every controller's scores."""
    from nnsmc_pin.sweep.loading import load_sweep_spec
    from nnsmc_pin.sweep.runner import run_sweep
    from nnsmc_pin.sweep.table import controller_summary, run_scores

    spec = load_sweep_spec("sweep-paper")
    with tempfile.TemporaryDirectory() as out:
        records = list(run_sweep(spec, out).records)
    source = "nnsmc-pin sweep sweep-paper: 324 runs of 5 s, native engine, generated dynamics"
    scores = run_scores(records)
    mass = {record.run.point: record.run.mass_scale for record in records}
    points: dict[tuple[object, ...], dict[str, float]] = defaultdict(dict)
    for score, record in zip(scores, records, strict=True):
        points[record.run.point][record.run.controller] = score

    def won(pool: Sequence[str] | None = None, where=lambda point: True) -> dict[str, int]:
        counts: dict[str, int] = defaultdict(int)
        for point, by_name in points.items():
            if where(point):
                entries = {n: s for n, s in by_name.items() if pool is None or n in pool}
                counts[min(sorted(entries), key=lambda n: entries[n])] += 1
        return counts

    everyone = won()
    rows = []
    for row in controller_summary(records):
        name = str(row["controller"])
        cells = [f"{math.degrees(float(row[k])):#.3g}" for k in ("median", "p90", "worst")]  # type: ignore[arg-type]
        rows.append((name, (*cells, f"{100 * everyone[name] / len(points):.0f} %")))
    names = sorted({r.run.controller for r in records})
    without = [n for n in names if n != "super_twisting"]
    low = won(where=lambda point: mass[point] == 0.7)
    low_without = won(without, where=lambda point: mass[point] == 0.7)
    rest = won(without)
    beats = sum(by_name["nnsmc"] < by_name["smc"] for by_name in points.values())
    n_low = sum(low.values())
    return [
        Table("| controller | median |", tuple(rows), after="## Robustness sweep", source=source),
        Quote(
            "wins {} % of the sweep",
            (f"{100 * everyone['super_twisting'] / len(points):.0f}",),
            source=source,
        ),
        Quote(
            "with masses 30 % too low it wins {} of the {}, NNSMC {} and Slotine-Li {}",
            (str(low["super_twisting"]), str(n_low), str(low["nnsmc"]), str(low["slotine_li"])),
            source=source,
        ),
        Quote(
            "Without it, Slotine-Li wins {} % and NNSMC {} %",
            (
                f"{100 * rest['slotine_li'] / len(points):.0f}",
                f"{100 * rest['nnsmc'] / len(points):.0f}",
            ),
            source=source,
        ),
        Quote(
            "where NNSMC wins {} % of the grid",
            (f"{100 * low_without['nnsmc'] / n_low:.0f}",),
            source=source,
        ),
        Quote(
            "NNSMC beats SMC at {} of the {} grid points", (str(beats), str(len(points))), source=source
        ),
    ]


SECTIONS = {
    "paper_sim": Section(paper_sim),
    "paper_sim_twisting": Section(paper_sim_twisting),
    "paper_exp": Section(paper_exp),
    "paper_bench": Section(paper_bench),
    "ramp_waypoints": Section(ramp_waypoints),
    "saturation": Section(saturation),
    "sweep_paper": Section(sweep_paper),
}
"""The page's sections."""
