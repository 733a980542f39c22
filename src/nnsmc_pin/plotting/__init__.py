"""Plotting layer: matplotlib figures of simulation results. The core never imports it."""

from nnsmc_pin.plotting.figures import (
    gains_figure,
    payload_figure,
    save_paper_figures,
    slopes_figure,
    tracking_error_figure,
    tracking_figure,
)

__all__ = [
    "gains_figure",
    "payload_figure",
    "save_paper_figures",
    "slopes_figure",
    "tracking_error_figure",
    "tracking_figure",
]
