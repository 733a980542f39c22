"""The paper's Figures 5-10 from simulation results.

Each function takes results by controller name and returns a ``matplotlib.figure.Figure``; angles are
converted to degrees here, at the edge, for the axis labels.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from nnsmc_pin.simulation.result import SimulationResult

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


def _style(name: str) -> dict[str, object]:
    return {"linestyle": LINE_STYLES.get(name, "-"), "color": COLORS.get(name), "label": name.upper()}


def _any(results: Mapping[str, SimulationResult]) -> SimulationResult:
    return next(iter(results.values()))


def _legend(fig: Figure, ax: plt.Axes, entries: int) -> None:
    fig.legend(
        *ax.get_legend_handles_labels(),
        loc="outside lower center",
        ncol=min(entries, 4),
        fontsize="small",
    )


def payload_figure(results: Mapping[str, SimulationResult]) -> Figure:
    """Figure 5: the external payload mass over time."""
    result = _any(results)
    fig, ax = plt.subplots(figsize=(6, 2.5), layout="constrained")
    ax.step(result.t, result.payload_mass, where="post", color="k")
    ax.set(xlabel="time [s]", ylabel="payload [kg]", title="External payload (Figure 5)")
    ax.grid(alpha=0.3)
    return fig


def tracking_figure(results: Mapping[str, SimulationResult]) -> Figure:
    """Figures 6a-8a: reference and actual position of each joint."""
    result = _any(results)
    fig, axes = plt.subplots(
        result.nv, 1, figsize=(7, 2.2 * result.nv), sharex=True, layout="constrained", squeeze=False
    )
    for joint, ax in enumerate(axes[:, 0]):
        ax.plot(result.t, np.rad2deg(result.q_ref[:, joint]), "k:", label="reference")
        for name, run in results.items():
            ax.plot(run.t, np.rad2deg(run.q[:, joint]), **_style(name))
        ax.set_ylabel(f"q{joint + 1} [deg]")
        ax.grid(alpha=0.3)
    _legend(fig, axes[0, 0], len(results) + 1)
    fig.suptitle("Tracking (Figures 6-8 a)")
    axes[-1, 0].set_xlabel("time [s]")
    return fig


def tracking_error_figure(results: Mapping[str, SimulationResult]) -> Figure:
    """Figures 6b-8b: tracking error e = q - q_d of each joint."""
    result = _any(results)
    fig, axes = plt.subplots(
        result.nv, 1, figsize=(7, 2.2 * result.nv), sharex=True, layout="constrained", squeeze=False
    )
    for joint, ax in enumerate(axes[:, 0]):
        for name, run in results.items():
            ax.plot(run.t, np.rad2deg(run.error[:, joint]), **_style(name))
        step = result.payload_step_time
        if step is not None:
            ax.axvline(step, color="grey", linewidth=0.8)
        ax.set_yscale("symlog", linthresh=ERROR_LINEAR_RANGE)
        ax.set_ylabel(f"e{joint + 1} [deg]")
        ax.grid(alpha=0.3)
    _legend(fig, axes[0, 0], len(results))
    fig.suptitle("Tracking error e = q - q_d (Figures 6-8 b)")
    axes[-1, 0].set_xlabel("time [s]")
    return fig


def _gain_grid(result: SimulationResult, names: list[tuple[str, str]], title: str) -> Figure:
    fig, axes = plt.subplots(
        len(names), 1, figsize=(7, 2.2 * len(names)), sharex=True, layout="constrained", squeeze=False
    )
    for (key, label), ax in zip(names, axes[:, 0], strict=True):
        values = result.gains[key]
        for joint in range(values.shape[1]):
            ax.plot(result.t, values[:, joint], label=f"joint {joint + 1}")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel("time [s]")
    return fig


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


def save_paper_figures(
    results: Mapping[str, SimulationResult], out: str | os.PathLike[str], adaptive: str = "nnsmc"
) -> list[Path]:
    """Write Figures 5-10 as PNG files into ``out`` (and ``hydraulics.png`` for a hydraulic run).

    Returns the paths written.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figures = {
        "fig05_payload": payload_figure(results),
        "fig06-08_tracking": tracking_figure(results),
        "fig06-08_errors": tracking_error_figure(results),
    }
    if adaptive in results and results[adaptive].gains:
        figures["fig09_gains"] = gains_figure(results[adaptive])
        figures["fig10_slopes"] = slopes_figure(results[adaptive])
    if any("p_a" in result.signals for result in results.values()):
        figures["hydraulics"] = hydraulics_figure(results)
    paths = []
    for name, fig in figures.items():
        path = out / f"{name}.png"
        fig.savefig(path, dpi=110)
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
    fig, axes = plt.subplots(
        3, n, figsize=(4.2 * n, 8.0), sharex=True, squeeze=False, layout="constrained"
    )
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
    _legend(fig, axes[0, 0], len(runs))
    fig.suptitle("Hydraulic bench: chamber pressures, spools, torque commanded vs delivered")
    return fig
