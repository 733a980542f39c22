"""Figures of a robustness sweep: score distributions per controller, and the worst cases.

They take the sweep's run records as input and import only the record and table modules, not
the runner or the simulator; the sweep machinery never imports this module (the ``sweep``
subcommand does, lazily, unless ``--no-plots``). The core library never imports it either.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plotting.figures import COLORS
from nnsmc_pin.schema import closest
from nnsmc_pin.sweep.record import RunRecord
from nnsmc_pin.sweep.table import AXES, JOINT_COMBINATION, run_scores
from nnsmc_pin.whole_files import written_whole


def _scale(metric: str) -> tuple[float, str]:
    return (math.degrees(1.0), "deg") if metric in ("rmse", "max_abs") else (1.0, "SI")


def distribution_figure(
    records: Sequence[RunRecord], metric: str = "rmse", window: str = "whole"
) -> Figure:
    """Box plot of the per-run score of each controller (log scale); failed runs are counted."""
    factor, unit = _scale(metric)
    scores = np.array(run_scores(records, metric, window))
    controllers = list(dict.fromkeys(record.run.controller for record in records))
    data, failed = [], []
    for controller in controllers:
        mine = np.array([s for s, r in zip(scores, records) if r.run.controller == controller])
        data.append(mine[np.isfinite(mine)] * factor)
        failed.append(int(np.sum(~np.isfinite(mine))))
    fig, ax = plt.subplots(figsize=(1.6 + 1.3 * len(controllers), 3.6), layout="constrained")
    boxes = ax.boxplot(data, patch_artist=True, showfliers=True)
    ax.set_xticks(range(1, len(controllers) + 1), controllers)
    for patch, controller in zip(boxes["boxes"], controllers):
        patch.set_facecolor(COLORS.get(controller, "tab:blue"))
        patch.set_alpha(0.5)
    for position, count in enumerate(failed, 1):
        if count:
            ax.annotate(
                f"{count} failed",
                (position, 1.0),
                xycoords=("data", "axes fraction"),
                ha="center",
                va="top",
                color="tab:red",
                fontsize=8,
            )
    ax.set_yscale("log")
    ax.set_ylabel(f"{metric} ({JOINT_COMBINATION[metric]} over joints) [{unit}]")
    ax.set_title(f"Sweep: {metric}, window {window!r}, {len(records)} runs")
    ax.grid(True, which="both", axis="y", alpha=0.3)
    return fig


def worst_case_figure(
    records: Sequence[RunRecord],
    metric: str = "rmse",
    window: str = "whole",
    axis: str = "payload_mass",
) -> Figure:
    """Worst (largest finite) score of each controller per value of ``axis``, as grouped bars.

    Raises:
        ConfigurationError: ``axis`` is not a grid axis (``nnsmc_pin.sweep.axes.AXES``).
    """
    if axis not in AXES:
        raise ConfigurationError(
            f"worst_case_figure: axis must be a grid axis, one of {', '.join(AXES)}; got "
            f"{axis!r}{closest(str(axis), AXES)}"
        )
    factor, unit = _scale(metric)
    scores = run_scores(records, metric, window)
    controllers = list(dict.fromkeys(record.run.controller for record in records))
    values = sorted({getattr(record.run, axis) for record in records})
    fig, ax = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
    width = 0.8 / len(controllers)
    for i, controller in enumerate(controllers):
        heights = []
        for value in values:
            mine = [
                s
                for s, r in zip(scores, records)
                if r.run.controller == controller and getattr(r.run, axis) == value
            ]
            finite = [s for s in mine if math.isfinite(s)]
            heights.append(max(finite) * factor if finite else np.nan)
        positions = np.arange(len(values)) + (i - (len(controllers) - 1) / 2) * width
        ax.bar(positions, heights, width, label=controller, color=COLORS.get(controller))
    ax.set_xticks(np.arange(len(values)), [f"{v:g}" for v in values])
    ax.set_xlabel(axis)
    ax.set_yscale("log")
    ax.set_ylabel(f"worst {metric} [{unit}]")
    ax.set_title(f"Worst case per {axis} (finite runs)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", axis="y", alpha=0.3)
    return fig


def save_sweep_figures(
    records: Sequence[RunRecord], out: str | os.PathLike[str], metric: str = "rmse"
) -> list[Path]:
    """Write ``sweep_distribution.png`` and ``sweep_worst_case.png`` to ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in (
        ("sweep_distribution.png", distribution_figure(records, metric)),
        ("sweep_worst_case.png", worst_case_figure(records, metric)),
    ):
        path = out / name
        with written_whole(path) as temporary:
            fig.savefig(temporary, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths
