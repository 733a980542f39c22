"""Figures of an identification: held-out torques, predicted and measured, and the confidence."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.identification.identify import Identification
from nnsmc_pin.plotting.figures import FIGURE_DPI, PNG_OPTIONS
from nnsmc_pin.whole_files import written_whole


def holdout_torque_figure(run: Identification) -> Figure:
    """Measured and predicted joint torques on the held-out samples, one panel per joint."""
    if not run.holdout:
        raise ConfigurationError(
            "The identification has no held-out data (holdout = 0): nothing to plot."
        )
    data, predicted = run.holdout[0], run.predicted[0]
    nv = data.nv
    fig, axes = plt.subplots(nv, 1, figsize=(7.0, 1.9 * nv + 0.6), sharex=True, squeeze=False)
    for j, ax in enumerate(axes[:, 0]):
        ax.plot(data.t, data.tau[:, j], color="0.3", lw=1.0, label="measured")
        ax.plot(data.t, predicted[:, j], color="tab:red", lw=0.9, ls="--", label="predicted")
        ax.set_ylabel(f"tau{j + 1} [N m]")
    axes[0, 0].legend(loc="upper right", fontsize="small")
    axes[-1, 0].set_xlabel("t [s]")
    rms = "" if run.holdout_rms is None else ", RMS " + ", ".join(f"{x:.3g}" for x in run.holdout_rms)
    fig.suptitle(f"Held-out torques ({run.estimate.method}{rms} N m)", fontsize="medium")
    fig.tight_layout()
    return fig


def parameter_confidence_figure(run: Identification) -> Figure:
    """Each base parameter's relative standard error, the identification threshold marked."""
    report = run.report
    values = np.array([p.relative_std for p in report.parameters])
    shown = np.where(np.isfinite(values), values, 1e3)
    fig, ax = plt.subplots(figsize=(7.0, 0.28 * len(values) + 1.2))
    colors = ["tab:blue" if p.identifiable else "tab:gray" for p in report.parameters]
    ax.barh(np.arange(len(values)), np.maximum(shown, 1e-6), color=colors)
    ax.set_xscale("log")
    ax.axvline(
        report.threshold, color="tab:red", lw=1.0, ls="--", label=f"threshold {report.threshold:g}"
    )
    ax.set_yticks(np.arange(len(values)), [p.name[:48] for p in report.parameters], fontsize="x-small")
    ax.invert_yaxis()
    ax.set_xlabel("relative standard error (gray: not identified)")
    ax.legend(loc="lower right", fontsize="small")
    fig.tight_layout()
    return fig


def save_identification_figures(run: Identification, folder: str | os.PathLike[str]) -> list[Path]:
    """Write ``holdout_torque.png`` (when there is held-out data) and ``parameter_confidence.png``."""
    out = Path(folder)
    figures = {"parameter_confidence.png": parameter_confidence_figure(run)}
    if run.holdout:
        figures["holdout_torque.png"] = holdout_torque_figure(run)
    written = []
    for name, fig in figures.items():
        path = out / name
        with written_whole(path) as temporary:
            fig.savefig(temporary, dpi=FIGURE_DPI, format="png", pil_kwargs=PNG_OPTIONS)
        plt.close(fig)
        written.append(path)
    return written
