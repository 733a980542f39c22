"""The README's "Which gradient" tables: the NNSMC's two slope-gradient paths, k2's rate, the box.

    python benchmarks/gradient_paths.py [--quick]

Prints, as Markdown, for ``nnsmc`` with ``gradient_path="network"`` (eq. 38-39) and ``"full"``
(both paths), and with a separate rate for ``k2`` (:data:`K2_RATE`):

1. RMSE per joint, whole run and after the payload [deg], on ``paper-sim`` and ``paper-exp``;
2. on the samples where the slopes adapt, the fraction where the network-only step of
   ``lambda1`` / ``lambda2`` has the sign of the full gradient's descent;
3. the median over the ``sweep-paper`` grid (36 points, all of it) of the RMSE per joint, and how
   many grid points each variant wins;
4. the final k2 / Table 2's alpha;
5. how many joints end on a face of the box, per weight, on every bundled scenario.

Native engine throughout; ``--quick`` runs 2 s of each scenario and 4 grid points (a smoke test).
"""

from __future__ import annotations

import argparse
import tempfile
import tomllib
from importlib import resources

import numpy as np

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.adaptation import ADAPTATION_RATES
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.controllers.smc import TABLE2_SWITCHING_GAIN
from nnsmc_pin.controllers.weights import WEIGHT_NAMES
from nnsmc_pin.metrics import metric_windows, rmse
from nnsmc_pin.simulation import simulate
from nnsmc_pin.studies import controller_options
from nnsmc_pin.studies.gradient_study import bound_occupancy, descent_agreement
from nnsmc_pin.sweep.loading import parse_sweep_spec
from nnsmc_pin.sweep.runner import run_sweep

K2_RATE = ADAPTATION_RATES[2] * TABLE2_SWITCHING_GAIN[0] / 12.5
"""The candidate separate rho of k2: k1's, scaled by alpha / K of Table 2 (0.005 / 12.5), so that
each gain alone moves by its own Table 2 value per second (k1's derivation, with k2's scale)."""


def variants(dt: float) -> dict[str, dict[str, object]]:
    """Constructor keywords of each variant of ``nnsmc`` compared here."""
    rates = np.array(ADAPTATION_RATES) / dt
    rates[3] = K2_RATE / dt
    return {
        "network": {"gradient_path": "network"},
        "full": {"gradient_path": "full"},
        "network, own k2 rate": {"gradient_path": "network", "learning_rates": rates.tolist()},
    }


def run(scenario_name: str, options: dict[str, object], duration: float | None):
    scenario = load_scenario(scenario_name)
    robot = load_robot(scenario.robot)
    gains = controller_options(scenario, "nnsmc") | options
    controller = make_controller("nnsmc", robot, scenario.dt, **gains)
    result = simulate(scenario, controller, duration=duration, engine="native")
    return result, controller


def scenario_tables(duration: float | None) -> None:
    print(
        "| scenario | variant | RMSE whole [deg] | RMSE after payload [deg] | network-only "
        "lambda1 / lambda2 steps with the full descent's sign, per joint | final k2 / Table 2 alpha |"
    )
    print("|---|---|---|---|---|---|")
    for name in ("paper-sim", "paper-exp"):
        dt = load_scenario(name).dt
        for label, options in variants(dt).items():
            result, controller = run(name, options, duration)
            windows = metric_windows(result)
            cells = []
            for window in ("whole", "after"):
                if window not in windows:
                    cells.append("-")
                    continue
                start, stop = windows[window]
                mask = (result.t >= start) & (result.t < stop)
                cells.append(" / ".join(f"{x:.4f}" for x in np.degrees(rmse(result.error[mask]))))
            agreement = descent_agreement(result, controller)
            signs = " ; ".join(
                "-" if n == 0 else f"{a:.0%} / {b:.0%}"
                for n, a, b in zip(agreement.samples, agreement.lambda1, agreement.lambda2)
            )
            k2 = controller.weights.k2 / np.asarray(TABLE2_SWITCHING_GAIN)
            ratio = " / ".join(f"{x:.0f}" for x in k2)
            print(f"| {name} | {label} | {cells[0]} | {cells[1]} | {signs} | {ratio} |")


def sweep_table(quick: bool) -> None:
    path = resources.files("nnsmc_pin.scenarios").joinpath("sweep-paper.toml")
    data = tomllib.loads(path.read_text())
    base = load_scenario(data["scenario"])
    labels = {}
    data["variants"] = {}
    for i, (label, options) in enumerate(variants(base.dt).items()):
        key = f"nnsmc-v{i}"
        labels[key] = label
        data["variants"][key] = {"controller": "nnsmc", **options}
    data["controllers"] = list(labels)
    if quick:
        data["grid"] = {**data["grid"], "mass_scale": [1.0], "friction_scale": [1.0]}
        data["grid"]["payload_mass"] = [0.0, 2.0]
    spec = parse_sweep_spec(data)
    with tempfile.TemporaryDirectory() as out:
        outcome = run_sweep(spec, out, workers=2, engine="native")
    per = {key: {} for key in labels}  # key -> window -> list of per-joint RMSE rows
    combined = {key: [] for key in labels}
    for record in outcome.records:
        assert record.status == "ok", record.error
        values = {(j, w): v for j, w, m, v in record.metrics if m == "rmse"}
        key = record.run.controller
        for window in ("whole", "after"):
            joints = sorted(j for j, w in values if w == window and j > 0)
            per[key].setdefault(window, []).append([values[j, window] for j in joints])
        joints = sorted(j for j, w in values if w == "whole" and j > 0)
        combined[key].append(float(np.sqrt(np.mean([values[j, "whole"] ** 2 for j in joints]))))
    scores = np.array([combined[key] for key in labels])  # (variants, points)
    wins = np.bincount(np.argmin(scores, axis=0), minlength=len(labels))
    points = scores.shape[1]
    after = np.array([per[key]["after"] for key in labels])  # (variants, points, joints)
    after_wins = [(np.argmin(after, axis=0) == i).sum(axis=0) for i in range(len(labels))]
    print(f"\nsweep-paper, {points} grid points of {spec.duration} s (medians over the grid)\n")
    print(
        "| variant | RMSE whole [deg] | RMSE after payload [deg] | combined whole | points won "
        "(combined whole) | points won after payload, per joint |"
    )
    print("|---|---|---|---|---|---|")
    for i, key in enumerate(labels):
        cells = [
            " / ".join(f"{x:.4f}" for x in np.degrees(np.median(per[key][w], axis=0)))
            for w in ("whole", "after")
        ]
        median = np.degrees(np.median(scores[i]))
        won = " / ".join(str(x) for x in after_wins[i])
        print(f"| {labels[key]} | {cells[0]} | {cells[1]} | {median:.4f} | {wins[i]}/{points} | {won} |")


def occupancy_table(duration: float | None) -> None:
    print("\nJoints whose weight ends on a face of its box (up: upper bound, low: lower bound)\n")
    print(f"| scenario | variant | {' | '.join(WEIGHT_NAMES)} |")
    print("|---|---|" + "---|" * len(WEIGHT_NAMES))
    for name in ("paper-sim", "paper-exp", "ur5-sim", "panda-sim"):
        for label in ("network", "full"):
            _, controller = run(name, {"gradient_path": label}, duration)
            cells = bound_occupancy(controller).cells()
            print(f"| {name} | {label} | {' | '.join(cells)} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 s runs and 4 grid points")
    args = parser.parse_args()
    duration = 2.0 if args.quick else None
    scenario_tables(duration)
    sweep_table(args.quick)
    occupancy_table(duration)


if __name__ == "__main__":
    main()
