"""The paper's Figures 5-10 from simulation results.

Each function takes results by controller name and returns a ``matplotlib.figure.Figure``; angles are
converted to degrees here, at the edge, for the axis labels.

Each figure is laid out once, when it is built (:func:`_lay_out`), and has no layout engine: a
constrained layout would be solved again at every draw, and saving draws twice with one. That, and
PNG's fast deflate level, halves the cost of :func:`save_paper_figures`, which is matplotlib's fixed
cost per figure, not the 40k points of each line.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.layout_engine import TightLayoutEngine
from matplotlib.legend import Legend

from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.whole_files import written_whole

LINE_STYLES = {
    "pd": "-.",
    "pdg": ":",
    "smc": "-",
    "nnsmc": "--",
    "slotine_li": "-",
    "asmc": "-.",
    "nnsmc_fd": ":",
    "nnsmc_auto": "--",
}
COLORS = {
    "pd": "tab:green",
    "pdg": "tab:purple",
    "smc": "tab:orange",
    "nnsmc": "tab:red",
    "slotine_li": "tab:blue",
    "asmc": "tab:brown",
    "nnsmc_fd": "tab:pink",
    "nnsmc_auto": "tab:cyan",
}
ERROR_LINEAR_RANGE = 0.1
"""[deg] The error axes are linear within +-0.1 deg and logarithmic beyond, so that PD's large error
and the sliding-mode controllers' small one show in one plot."""
FIGURE_DPI = 110
"""Resolution of the saved PNG files [dots per inch]; :func:`save_paper_figures` lays them out at it."""
PNG_OPTIONS = {"compress_level": 1}
"""Pillow's PNG options: zlib level 1 instead of 6 encodes several times faster, for files about
1.3x larger (line plots on white compress well either way)."""
LAYOUT_PAD = 0.3
"""Space between the figure's edges and what it holds [fraction of the font size]."""
AXES_PAD = 0.5
"""Space between neighbouring axes and their labels [fraction of the font size]."""
LEGEND_GAP = 0.01
"""Space between a figure-wide legend and the axes above it [fraction of the figure height]."""


def _style(name: str) -> dict[str, object]:
    return {"linestyle": LINE_STYLES.get(name, "-"), "color": COLORS.get(name), "label": name.upper()}


def _any(results: Mapping[str, SimulationResult]) -> SimulationResult:
    return next(iter(results.values()))


def _legend(fig: Figure, ax: plt.Axes, entries: int) -> Legend:
    """The legend of ``ax``'s lines, for the whole figure, centred below the axes."""
    return fig.legend(
        *ax.get_legend_handles_labels(),
        loc="lower center",
        ncol=min(entries, 4),
        fontsize="small",
    )


def _lay_out(fig: Figure, legend: Legend | None = None, title: str | None = None) -> Figure:
    """Place the axes once, tightly around their labels, below ``title`` and above ``legend``.

    A tight layout solved now, not a layout engine kept on the figure: an engine would solve it
    again at every draw. The lines are clipped to their axes, so they do not take part. The pads
    place the axes where constrained layout did, to 0.006 of the figure: 3 pt at the edges, 5 pt
    between axes; the title sits at the top edge's pad, as constrained layout put it.
    """
    edge = LAYOUT_PAD * plt.rcParams["font.size"] / 72.0  # [in], as the tight layout counts it
    if title is not None:
        fig.suptitle(title, y=1.0 - edge / fig.get_figheight())
    bottom = 0.0
    if legend is not None:
        bottom = legend.get_window_extent().height / fig.bbox.height + LEGEND_GAP
    rect = (0.0, bottom, 1.0, 1.0)
    TightLayoutEngine(rect=rect, pad=LAYOUT_PAD, h_pad=AXES_PAD, w_pad=AXES_PAD).execute(fig)
    return fig


def payload_figure(results: Mapping[str, SimulationResult]) -> Figure:
    """Figure 5: the external payload mass over time."""
    result = _any(results)
    fig, ax = plt.subplots(figsize=(6, 2.5))
    ax.step(result.t, result.payload_mass, where="post", color="k")
    ax.set(xlabel="time [s]", ylabel="payload [kg]", title="External payload (Figure 5)")
    ax.grid(alpha=0.3)
    return _lay_out(fig)


def tracking_figure(results: Mapping[str, SimulationResult]) -> Figure:
    """Figures 6a-8a: reference and actual position of each joint."""
    result = _any(results)
    fig, axes = plt.subplots(result.nv, 1, figsize=(7, 2.2 * result.nv), sharex=True, squeeze=False)
    for joint, ax in enumerate(axes[:, 0]):
        ax.plot(result.t, np.rad2deg(result.q_ref[:, joint]), "k:", label="reference")
        for name, run in results.items():
            ax.plot(run.t, np.rad2deg(run.q[:, joint]), **_style(name))
        ax.set_ylabel(f"q{joint + 1} [deg]")
        ax.grid(alpha=0.3)
    legend = _legend(fig, axes[0, 0], len(results) + 1)
    axes[-1, 0].set_xlabel("time [s]")
    return _lay_out(fig, legend, "Tracking (Figures 6-8 a)")


def tracking_error_figure(results: Mapping[str, SimulationResult]) -> Figure:
    """Figures 6b-8b: tracking error e = q - q_d of each joint."""
    result = _any(results)
    fig, axes = plt.subplots(result.nv, 1, figsize=(7, 2.2 * result.nv), sharex=True, squeeze=False)
    for joint, ax in enumerate(axes[:, 0]):
        for name, run in results.items():
            ax.plot(run.t, np.rad2deg(run.error[:, joint]), **_style(name))
        step = result.payload_step_time
        if step is not None:
            ax.axvline(step, color="grey", linewidth=0.8)
        ax.set_yscale("symlog", linthresh=ERROR_LINEAR_RANGE)
        ax.set_ylabel(f"e{joint + 1} [deg]")
        ax.grid(alpha=0.3)
    legend = _legend(fig, axes[0, 0], len(results))
    axes[-1, 0].set_xlabel("time [s]")
    return _lay_out(fig, legend, "Tracking error e = q - q_d (Figures 6-8 b)")


def _gain_grid(result: SimulationResult, names: list[tuple[str, str]], title: str) -> Figure:
    fig, axes = plt.subplots(len(names), 1, figsize=(7, 2.2 * len(names)), sharex=True, squeeze=False)
    for (key, label), ax in zip(names, axes[:, 0], strict=True):
        values = result.gains[key]
        for joint in range(values.shape[1]):
            ax.plot(result.t, values[:, joint], label=f"joint {joint + 1}")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel("time [s]")
    return _lay_out(fig)


def gains_figure(result: SimulationResult) -> Figure:
    """Figure 9: the adapted robust gains k1 (K), k2 (alpha) and k3 (offset) of each joint."""
    return _gain_grid(
        result,
        [("k1", "K = k1 [N m s/rad]"), ("k2", "alpha = k2 [N m]"), ("k3", "offset k3 [N m]")],
        "Adaptive gains (Figure 9)",
    )


def slopes_figure(result: SimulationResult) -> Figure:
    """Figure 10: the sliding-surface weights lambda1 (on e), lambda2 (on edot) and their ratio."""
    return _gain_grid(
        result,
        [
            ("lambda1", "lambda1 (on e) [1/s]"),
            ("lambda2", "lambda2 (on edot) [-]"),
            ("lambda_eqv", "lambda1 / lambda2 [1/s]"),
        ],
        "Sliding-surface slopes (Figure 10)",
    )


def paper_figures(
    results: Mapping[str, SimulationResult], adaptive: str = "nnsmc"
) -> dict[str, Callable[[], Figure]]:
    """The figures ``results`` have data for, by file stem, each as a function that draws it.

    Figures 5-8 always; Figures 9-10 when ``adaptive`` (a controller name) adapted its gains;
    ``hydraulics`` when a run logged the hydraulic plant's signals.
    """
    figures: dict[str, Callable[[], Figure]] = {
        "fig05_payload": lambda: payload_figure(results),
        "fig06-08_tracking": lambda: tracking_figure(results),
        "fig06-08_errors": lambda: tracking_error_figure(results),
    }
    if adaptive in results and results[adaptive].gains:
        figures["fig09_gains"] = lambda: gains_figure(results[adaptive])
        figures["fig10_slopes"] = lambda: slopes_figure(results[adaptive])
    if any("p_a" in result.signals for result in results.values()):
        figures["hydraulics"] = lambda: hydraulics_figure(results)
    return figures


def save_paper_figures(
    results: Mapping[str, SimulationResult],
    out: str | os.PathLike[str],
    adaptive: str = "nnsmc",
    names: Sequence[str] | None = None,
) -> list[Path]:
    """Write Figures 5-10 as PNG files into ``out`` (and ``hydraulics.png`` for a hydraulic run).

    Args:
        results: Runs by controller name.
        out: Output folder, created if missing.
        adaptive: The controller whose adapted gains Figures 9-10 show.
        names: Only these file stems of :func:`paper_figures` (others are skipped); all by default.

    Returns:
        The paths written, in the order of :func:`paper_figures`.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, draw in paper_figures(results, adaptive).items():
        if names is not None and name not in names:
            continue
        with plt.rc_context({"figure.dpi": FIGURE_DPI}):  # laid out at the resolution it is saved at
            fig = draw()
        path = out / f"{name}.png"
        with written_whole(path) as temporary:
            fig.savefig(temporary, dpi=FIGURE_DPI, pil_kwargs=PNG_OPTIONS)
        plt.close(fig)
        paths.append(path)
    return paths


def hydraulics_figure(results: Mapping[str, SimulationResult]) -> Figure:
    """The hydraulic bench: chamber pressures, spool positions, torque commanded vs delivered.

    One column per joint; rows: ``p_a`` and ``p_b`` [bar], spool position [-], and ``tau_cmd``
    (dashed) against the delivered ``tau`` (solid) [N m], for every run that logged them.
    """
    runs = {name: r for name, r in results.items() if "p_a" in r.signals}
    first = next(iter(runs.values()))
    n = first.nv
    fig, axes = plt.subplots(3, n, figsize=(4.2 * n, 8.0), sharex=True, squeeze=False)
    for name, result in runs.items():
        style = _style(name)
        for j in range(n):
            axes[0, j].plot(result.t, result.signals["p_a"][:, j] / 1e5, **style)
            axes[0, j].plot(result.t, result.signals["p_b"][:, j] / 1e5, color=style["color"], alpha=0.5)
            axes[1, j].plot(result.t, result.signals["spool"][:, j], **style)
            axes[2, j].plot(result.t, result.tau[:, j], **style)
            axes[2, j].plot(
                result.t, result.tau_cmd[:, j], color=style["color"], linestyle=":", linewidth=0.8
            )
    for j in range(n):
        axes[0, j].set_title(f"joint {j + 1}")
        axes[0, j].set_ylabel("p_a (solid), p_b (light) [bar]")
        axes[1, j].set_ylabel("spool x_v [-]")
        axes[2, j].set_ylabel("tau delivered, commanded (dotted) [N m]")
        axes[2, j].set_xlabel("t [s]")
        for ax in axes[:, j]:
            ax.grid(True, alpha=0.3)
    legend = _legend(fig, axes[0, 0], len(runs))
    title = "Hydraulic bench: chamber pressures, spools, torque commanded vs delivered"
    return _lay_out(fig, legend, title)
