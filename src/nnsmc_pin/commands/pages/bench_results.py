"""The numbers of ``docs/paper/hydraulic-bench.md``: the bench's sweep, its loop modes and its runs.

Every run is ``paper-bench`` (20 s, payload at 10 s) or ``paper-exp`` on the kernel with the
generated dynamics; the inner loop is the torque loop unless a section says otherwise.
"""

from __future__ import annotations

import math
import tempfile

import numpy as np

from nnsmc_pin.commands.pages import Section
from nnsmc_pin.commands.pages.numbers import Item, Quote, Table
from nnsmc_pin.metrics import tracking_metrics
from nnsmc_pin.metrics.window_selection import metric_windows
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.studies.experiment import run_comparison
from nnsmc_pin.studies.scenario_edits import with_gains

PRINTED = {"pd": "PD", "pdg": "PD+G", "smc": "SMC", "nnsmc": "NNSMC"}
"""The page's names of the controllers."""

AXIS_ROWS = {
    "supply_pressure_scale": {0.5: "p_s x 0.5", 1.0: "p_s x 1"},
    "bulk_modulus_scale": {0.25: "beta x 0.25", 1.0: "beta x 1"},
    "valve_bandwidth_scale": {0.5: "x 0.5", 1.0: "x 1", 2.0: "x 2"},
}
"""The sweep table's rows: the axis values the page shows, by the key of their row."""

BENCH = "paper-bench, 20 s, torque loop, kernel, generated dynamics"


def _deg(values, digits: int = 3) -> list[str]:
    return [f"{math.degrees(v):.{digits}f}" for v in values]


def sweep_bench() -> list[Item]:
    """``nnsmc-pin sweep sweep-bench``: 81 runs, the medians and wins per axis value."""
    from nnsmc_pin.sweep.loading import load_sweep_spec
    from nnsmc_pin.sweep.runner import run_sweep
    from nnsmc_pin.sweep.table import run_scores, wins_by

    with tempfile.TemporaryDirectory() as out:
        records = list(run_sweep(load_sweep_spec("sweep-bench"), out).records)
    source = "nnsmc-pin sweep sweep-bench: 81 runs of 20 s, kernel, generated dynamics"
    rows = []
    for axis, shown in AXIS_ROWS.items():
        table = wins_by(records, axis)
        for value, key in shown.items():
            entries = table[value]
            winner = max(entries, key=lambda c: entries[c][1])
            cells = [f"{math.degrees(entries[c][0]):#.3g}" for c in ("pdg", "smc", "nnsmc")]
            rows.append((key, (*cells, f"{PRINTED[winner]} {100 * entries[winner][1]:.0f} %")))
    smc = [
        math.degrees(entries["smc"][0])
        for axis in AXIS_ROWS
        for entries in wins_by(records, axis).values()
    ]
    worst = max(
        s for s, r in zip(run_scores(records), records, strict=True) if r.run.controller == "nnsmc"
    )
    return [
        Table("| axis value | PD+G |", tuple(rows), source=source),
        Quote(
            "SMC barely notices the bench ({}-{} deg everywhere)",
            (f"{min(smc):#.3g}", f"{max(smc):#.3g}"),
            source=source,
        ),
        Quote(
            "with 160 Hz valves it wins {} % of the points",
            (f"{100 * wins_by(records, 'valve_bandwidth_scale')[2.0]['nnsmc'][1]:.0f}",),
            source=source,
        ),
        Quote("Its worst point ({} deg)", (f"{math.degrees(worst):.1f}",), source=source),
    ]


def modes() -> list[Item]:
    """``python -m nnsmc_pin.studies.bench_modes``: the three loop modes' table and its text."""
    from nnsmc_pin.studies.bench_modes import bench_modes, markdown

    rows = bench_modes()
    source = "python -m nnsmc_pin.studies.bench_modes: paper-bench, 20 s, kernel, generated dynamics"
    cells = []
    for line in markdown(rows).splitlines()[2:]:
        mode, name, *rest = (c.strip() for c in line.strip().strip("|").split("|"))
        cells.append((f"{mode} {PRINTED[name]}", tuple(rest)))
    by = {(r.mode, r.controller): r for r in rows}
    torque_nnsmc, torque_smc = by["torque", "nnsmc"].rmse, by["torque", "smc"].rmse
    return [
        Table("| loop | controller |", tuple(cells), keys=2, source=source),
        Quote(
            "SMC's joint 2 lags ({} deg)",
            (f"{math.degrees(by['valve', 'smc'].rmse[1]):.1f}",),
            source=source + ", valve mode",
        ),
        Quote(
            "most of the time, {} % of the samples on joint 3",
            (f"{100 * by['valve', 'nnsmc'].saturation[2]:.0f}",),
            source=source + ", valve mode",
        ),
        Quote(
            "destabilize joint 1 ({} deg)",
            (f"{math.degrees(by['direct', 'nnsmc'].rmse[0]):.0f}",),
            source=source + ", direct mode",
        ),
        Quote(
            "On joint 3 it is {}x worse than SMC, on joint 1 {}x",
            (f"{torque_nnsmc[2] / torque_smc[2]:.1f}", f"{torque_nnsmc[0] / torque_smc[0]:.1f}"),
            source=source + ", torque loop",
        ),
    ]


def _scaled_rates(scenario_name: str, scales) -> dict[float, np.ndarray]:
    """NNSMC's RMSE after the payload [rad] with its learning rates times each scale."""
    from nnsmc_pin.controllers.adaptation import default_learning_rates
    from nnsmc_pin.studies.experiment import controller_options, run_controller

    scenario = load_scenario(scenario_name)
    rates = controller_options(scenario, "nnsmc").get("learning_rates")
    rates = default_learning_rates(scenario.dt, 3) if rates is None else np.asarray(rates)
    out = {}
    for scale in scales:
        result = run_controller(with_gains(scenario, "nnsmc", learning_rates=rates * scale), "nnsmc")
        window = metric_windows(result, windows=scenario.windows)["after"]
        out[scale] = tracking_metrics(result, *window).rmse
    return out


def learning_rates() -> list[Item]:
    """The torque sources' RMSEs and the scan of NNSMC's learning rates (Remark 4)."""
    exp = load_scenario("paper-exp")
    results = run_comparison(exp, list(PRINTED))
    after = {
        n: tracking_metrics(r, *metric_windows(r, windows=exp.windows)["after"]).rmse
        for n, r in results.items()
    }
    bench = _scaled_rates("paper-bench", (0.1, 0.3, 1.0))
    exp_scaled = _scaled_rates("paper-exp", (0.3,))[0.3]
    smc = tracking_metrics(
        run_comparison(load_scenario("paper-bench"), ["smc"])["smc"], 10.0, math.inf
    ).rmse
    src = "NNSMC with its learning rates scaled, paper-exp and " + BENCH
    return [
        Quote(
            "(true state): PD {} / {} / {}, PD+G {} / {} / {}, SMC {} / {} / {}, NNSMC {} / {} / {} deg",
            tuple(f"{math.degrees(v):.4g}" for n in PRINTED for v in after[n]),
            source=src,
        ),
        Quote(
            "(Remark 4): {} / {} / {} on `paper-exp`, {} / {} / {} on the torque-loop bench",
            (*_deg(exp_scaled), *_deg(bench[0.3])),
            source=src,
        ),
        Quote(
            "on joint 2 at x 0.3 ({} deg against {} unscaled)",
            (f"{math.degrees(bench[0.3][1]):.2f}", f"{math.degrees(bench[1.0][1]):.2f}"),
            source=src,
        ),
        Quote(
            "on joint 3 at x 0.1 ({} deg against {}); x 0.3 gives {} deg",
            (
                f"{math.degrees(bench[0.1][2]):.2f}",
                f"{math.degrees(bench[1.0][2]):.2f}",
                f"{math.degrees(bench[0.3][2]):.2f}",
            ),
            source=src,
        ),
        Quote(
            "It still loses joint 1 ({} against {} deg)", (*_deg([bench[0.3][0], smc[0]]),), source=src
        ),
    ]


def valve_lag() -> list[Item]:
    """Valve mode's SMC lag on joint 2: the flow-gain scan and the gravity feed-forward (§3)."""
    from nnsmc_pin.studies.valve_lag import gravity_share, valve_gain_scan

    scan = valve_gain_scan()
    share = gravity_share()
    source = (
        "python -m nnsmc_pin.studies.valve_lag: paper-bench in valve mode, kernel, generated dynamics"
    )
    lag = [math.degrees(v[1]) for v in scan.values()]
    return [
        Quote(
            "halving or doubling the valves' flow gain leaves it at {} / {} / {} deg (x 0.5 / 1 / 2)",
            tuple(f"{v:.2f}" for v in lag),
            source=source,
        ),
        Quote(
            "Its error on joint 2 follows `G^(q)` (correlation {})",
            (f"{share.correlation[1]:.3f}",),
            source=source,
        ),
        Quote(
            "`G^ / (K lambda)` explains {} % of the error's variance, with an RMS of {} deg against "
            "its RMSE of {} deg",
            (
                f"{100 * share.correlation[1] ** 2:.1f}",
                f"{math.degrees(share.predicted[1]):.2f}",
                f"{math.degrees(share.rmse[1]):.2f}",
            ),
            source=source,
        ),
        Quote(
            "The feed-forward's RMS is {} times the whole command's",
            (f"{share.share[1]:.2f}",),
            source=source,
        ),
    ]


def below_atmosphere() -> list[Item]:
    """How long joint 3's chambers spend below atmospheric pressure, per loop mode and law (§3)."""
    from nnsmc_pin.studies.below_atmosphere import below_atmosphere as shares

    found = shares()
    source = "python -m nnsmc_pin.studies.below_atmosphere: " + BENCH.replace("torque loop, ", "")
    rows = tuple(
        (f"{mode} {PRINTED[name]}", (" / ".join(f"{100 * v:.1f}" for v in share),))
        for (mode, name), share in found.items()
    )
    return [
        Table("| loop | controller | below atmospheric", rows, keys=2, source=source),
        Quote(
            "with NNSMC in the valve and torque loops joint 3 spends {}-{} % of the run there, with "
            "the fixed-gain laws in valve mode {}-{} %",
            (
                *(f"{100 * v:.0f}" for v in sorted(found[m, "nnsmc"][2] for m in ("valve", "torque"))),
                f"{100 * min(found['valve', n][2] for n in ('pd', 'pdg', 'smc')):.0f}",
                f"{100 * max(found['valve', n][2] for n in ('pd', 'pdg', 'smc')):.0f}",
            ),
            source=source,
        ),
    ]


def _supply_draw(result, window: float = 0.05) -> tuple[float, float]:
    """The valves' draw from the supply [m^3/s]: its largest ``window`` average, and the run's mean."""
    from nnsmc_pin.plant.hydraulics import load_hydraulic_parameters, supply
    from nnsmc_pin.plant.hydraulics.balances import SUPPLY_SIGNAL
    from nnsmc_pin.plant.hydraulics.chamber import Oil

    parameters = load_hydraulic_parameters()
    spec, oil = supply.supply_spec(parameters.supply, parameters.fluid), Oil.of(parameters.fluid)
    column = {name: i for i, name in enumerate(SUPPLY_SIGNAL)}
    signal = result.signals["supply"]
    stored = np.array([supply.content(spec, oil, p) for p in signal[:, column["supply_pressure"]]])
    # What left the node: the pump's delivery less its relief's and the node's own filling.
    drawn = signal[:, column["pump_oil"]] - signal[:, column["supply_relief_oil"]] - stored
    dt = float(result.t[1] - result.t[0])
    k = max(1, round(window / dt))
    averaged = (drawn[k:] - drawn[:-k]) / (k * dt)
    return float(averaged.max()), float((drawn[-1] - drawn[0]) / (result.t[-1] - result.t[0]))


def nnsmc_run() -> list[Item]:
    """NNSMC's 20 s torque-loop run: its pressures, supply, energy, gains and torques."""
    from nnsmc_pin.plant.hydraulics.balances import SUPPLY_SIGNAL

    bench, exp = load_scenario("paper-bench"), load_scenario("paper-exp")
    runs = run_comparison(bench, ["smc", "nnsmc"])
    nnsmc = runs["nnsmc"]
    on_exp = run_comparison(exp, ["nnsmc"])["nnsmc"]
    signals = nnsmc.signals
    column = {name: i for i, name in enumerate(SUPPLY_SIGNAL)}
    supply = signals["supply"]
    joint3 = np.concatenate([signals["p_a"][:, 2], signals["p_b"][:, 2]])
    peak, mean = _supply_draw(nnsmc)
    smc_peak, _ = _supply_draw(runs["smc"])
    per_minute = 6e4  # [m^3/s] to [L/min]
    pumped = float(supply[-1, column["pump_energy"]] - supply[0, column["pump_energy"]])
    vented = float(
        supply[-1, column["supply_relief_energy"]] - supply[0, column["supply_relief_energy"]]
    )

    def listed(values, digits: int = 1) -> tuple[str, ...]:
        return tuple(f"{round(v, digits):g}" for v in values)

    gains = [(r.gains["lambda1"][-1], r.gains["k1"][-1]) for r in (nnsmc, on_exp)]
    delivered = np.sqrt(np.mean((nnsmc.tau - nnsmc.tau_cmd) ** 2, axis=0))
    return [
        Quote("pushes joint 3's chambers up to {} bar", (f"{joint3.max() / 1e5:.0f}",), source=BENCH),
        Quote(
            "and down to {} bar, onto their check valves", (f"{joint3.min() / 1e5:.2f}",), source=BENCH
        ),
        Quote(
            "hold the supply at {} bar or more",
            (f"{supply[:, column['supply_pressure']].min() / 1e5:.1f}",),
            source=BENCH,
        ),
        Quote(
            "NNSMC draws up to {} L/min averaged over 50 ms ({} L/min over the run), SMC up to {} L/min",
            (f"{peak * per_minute:.1f}", f"{mean * per_minute:.1f}", f"{smc_peak * per_minute:.2f}"),
            source=BENCH,
        ),
        Quote(
            "Most of the pump's {} kJ goes over its relief valve ({} kJ)",
            (f"{pumped / 1e3:.1f}", f"{vented / 1e3:.1f}"),
            source=BENCH,
        ),
        Quote(
            "`lambda1 = {}, {}, {}` and `K = {}, {}, {}` at 20 s, against `{}, {}, {}` and "
            "`{}, {}, {}` on `paper-exp`",
            (*listed(gains[0][0]), *listed(gains[0][1]), *listed(gains[1][0]), *listed(gains[1][1])),
            source=BENCH + "; and paper-exp",
        ),
        Quote(
            "the torque command peaks at {}, {} and {} N m",
            listed(np.abs(nnsmc.tau_cmd).max(axis=0), 0),
            source=BENCH,
        ),
        Quote(
            "The delivered torque's RMS difference to the command is {}, {} and {} N m",
            listed(delivered, 0),
            source=BENCH,
        ),
        Quote(
            "The valves saturate in {}, {} and {} % of the samples",
            listed(100 * np.mean(signals["valve_saturated"] > 0, axis=0), 0),
            source=BENCH + ", whole run",
        ),
        Quote(
            "strikes its end stop (up to {} N m of contact torque)",
            (f"{np.abs(signals['stop_torque'][:, 2]).max():.0f}",),
            source=BENCH,
        ),
    ]


SECTIONS = {
    "sweep_bench": Section(sweep_bench, long=True),
    "modes": Section(modes),
    "learning_rates": Section(learning_rates),
    "valve_lag": Section(valve_lag),
    "below_atmosphere": Section(below_atmosphere),
    "nnsmc_run": Section(nnsmc_run),
}
"""The page's sections."""
