"""Where ``nnsmc-pin compare`` spends its time, phase by phase, beside today's way of each phase.

Run on an idle machine:  python benchmarks/bench_compare.py [--runs 3]

Every "before / after" ratio is measured in this process (or, for imports and the whole command,
in fresh processes started from it, in turn), so it holds when the machine's speed drifts:

1. imports: ``import nnsmc_pin.cli`` in a fresh interpreter, against the same with scipy's
   interpolation and matplotlib, which the command imported before they became lazy.
2. simulation: the four paper controllers on ``paper-sim`` (40 s), one native batch; not this
   benchmark's concern (issue 16, sections 1-2), printed for the total.
3. saving: the four ``.npz`` files, ``np.savez`` (the default now) against ``np.savez_compressed``.
4. metrics: :func:`nnsmc_pin.metrics.metrics_rows` over the scenario's windows.
5. figures: today's settings (a constrained layout, solved again at the save's second draw; zlib
   level 6) against the laid-out-once figures and zlib level 1, both in this process, one after
   the other; then the figure processes of the command (1 and 2 of them), started before the
   simulation, timed from the hand-over of the saved files to the last PNG, while this process
   computes the metrics as the command does.
6. the whole command, warm, as a user runs it: wall time, and the part that is not the
   simulation (the command prints how long it simulated).
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import nnsmc_pin
from nnsmc_pin.commands.figure_workers import FigureWorkers
from nnsmc_pin.controllers.registry import PAPER_CONTROLLERS
from nnsmc_pin.metrics import metrics_rows
from nnsmc_pin.scenario import load_scenario
from nnsmc_pin.studies import run_comparison

PACKAGE_ROOT = str(Path(nnsmc_pin.__file__).resolve().parents[1])


def timed(function, *args, **kwargs):
    start = time.perf_counter()
    value = function(*args, **kwargs)
    return time.perf_counter() - start, value


def row(label: str, after: float, before: float | None = None, note: str = "") -> None:
    ratio = f"{after / before:6.2f}x of {before:6.3f} s" if before else " " * 20
    print(f"  {label:<44s} {after:7.3f} s   {ratio}   {note}")


def python(code: str) -> float:
    """Wall time of a fresh interpreter running ``code`` [s]."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, env={"PYTHONPATH": PACKAGE_ROOT})
    return time.perf_counter() - start


def imports(runs: int) -> None:
    now = "import nnsmc_pin.cli"
    before = now + "; import scipy.interpolate, matplotlib.pyplot"
    python(before)  # warm the file cache and the bytecode of both
    pairs = [(python(now), python(before)) for _ in range(runs)]
    row("1. imports (fresh interpreter)", *map(statistics.median, zip(*pairs)), "before: + scipy, mpl")


def save_all(results, folder: Path, compress: bool) -> dict[str, Path]:
    return {name: r.save_npz(folder / f"{name}.npz", compress=compress) for name, r in results.items()}


def figures_before(results, folder: Path) -> None:
    """Today's settings: a constrained layout engine on each figure, and zlib's default level."""
    import matplotlib.pyplot as plt

    from nnsmc_pin.plotting.figures import FIGURE_DPI, paper_figures

    for name, draw in paper_figures(results).items():
        fig = draw()
        fig.set_layout_engine("constrained")
        fig.savefig(folder / f"{name}.png", dpi=FIGURE_DPI)
        plt.close(fig)


def figures_after(results, folder: Path) -> None:
    from nnsmc_pin.plotting.figures import save_paper_figures

    save_paper_figures(results, folder)


def concurrent_figures(scenario, processes: int, folder: Path) -> tuple[float, float]:
    """(simulation [s], figures after the hand-over [s]) with ``processes`` figure processes."""
    with FigureWorkers(processes) as workers:
        simulation, results = timed(run_comparison, scenario, PAPER_CONTROLLERS)
        files = save_all(results, folder, compress=False)
        start = time.perf_counter()
        workers.draw(files, folder)
        metrics_rows(results.values(), windows=scenario.windows)
        workers.wait()
        return simulation, time.perf_counter() - start


def whole_command(runs: int) -> None:
    walls, simulations = [], []
    with tempfile.TemporaryDirectory() as folder:
        command = [sys.executable, "-m", "nnsmc_pin.cli", "compare", "--out", folder]
        for index in range(runs + 1):
            wall, done = timed(
                subprocess.run, command, check=True, capture_output=True, text=True,
                env={"PYTHONPATH": PACKAGE_ROOT},
            )  # fmt: skip
            if index:  # the first run is the warm-up
                walls.append(wall)
                simulations.append(float(re.search(r"Simulated .* in ([0-9.]+) s", done.stdout)[1]))
    wall, simulation = statistics.median(walls), statistics.median(simulations)
    row("6. whole `nnsmc-pin compare`, warm (median)", wall, None, "target <= 1.5 s")
    row("   of which not the simulation", wall - simulation, None, f"simulation {simulation:.2f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="repetitions of each measurement")
    runs = parser.parse_args().runs
    scenario = load_scenario("paper-sim")
    print(f"nnsmc-pin compare, phase by phase (paper-sim, {' '.join(PAPER_CONTROLLERS)}, 40 s)")
    print(f"  {'phase':<44s} {'now':>9s}   {'ratio to before':<20s}")
    imports(runs)
    simulation, results = timed(run_comparison, scenario, PAPER_CONTROLLERS)
    row("2. simulation (not this benchmark's concern)", simulation)
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        pairs = [
            (timed(save_all, results, folder, False)[0], timed(save_all, results, folder, True)[0])
            for _ in range(runs)
        ]
        plain = sum(path.stat().st_size for path in save_all(results, folder, False).values())
        packed = sum(path.stat().st_size for path in save_all(results, folder, True).values())
        note = f"{plain / 1e6:.0f} MB, before {packed / 1e6:.0f} MB"
        row("3. saving: np.savez / savez_compressed", *map(statistics.median, zip(*pairs)), note)
        windows = scenario.windows
        metrics = min(timed(metrics_rows, results.values(), windows=windows)[0] for _ in range(runs))
        row("4. metrics", metrics)
        figures_after(results, folder)  # matplotlib imported, fonts loaded, for both
        pairs = [
            (timed(figures_after, results, folder)[0], timed(figures_before, results, folder)[0])
            for _ in range(runs)
        ]
        serial = statistics.median(after for after, _ in pairs)
        row("5. figures, in-process, serial", serial, statistics.median(b for _, b in pairs))
        for processes in (1, 2):
            spans = [concurrent_figures(scenario, processes, folder)[1] for _ in range(runs)]
            label = f"   figure processes: {processes}, after the hand-over"
            row(label, statistics.median(spans), serial, "while the metrics run")
    whole_command(runs)


if __name__ == "__main__":
    main()
