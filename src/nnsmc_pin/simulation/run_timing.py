"""A run's mode and clock, resolved once from its scenario and the caller's overrides."""

from __future__ import annotations

from typing import NamedTuple

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.scenario.file_format import SIMULATION_MODES
from nnsmc_pin.scenario.scenario import Scenario
from nnsmc_pin.validation import check_scalar, positive_time, whole_multiple
from nnsmc_pin.work_bounds import MAX_SUBSTEPS


class RunTiming(NamedTuple):
    """The resolved mode and clock of a run; arguments left at None take the scenario's value."""

    mode: str
    dt: float
    """Control period [s]."""
    duration: float
    """Simulated time [s]."""
    steps: int
    """Control periods in the run."""
    log_period: float
    """Spacing of the logged samples [s]."""
    every: int
    """Control periods per logged sample."""
    substeps: int
    """RK4 steps per control period in sampled mode."""


def run_timing(
    scenario: Scenario,
    mode: str | None = None,
    dt: float | None = None,
    duration: float | None = None,
    log_period: float | None = None,
    substeps: int | None = None,
) -> RunTiming:
    """Resolve and check a run's mode, periods and counts against its scenario.

    Raises:
        ConfigurationError: An unknown mode, a non-positive time, a duration or log period that is
            not a whole multiple of ``dt``, or ``substeps`` not an integer in [1, 100000].
    """
    mode = scenario.mode if mode is None else mode
    if mode not in SIMULATION_MODES:
        raise ConfigurationError(f"mode must be one of {list(SIMULATION_MODES)}, got {mode!r}.")
    dt = positive_time(scenario.dt if dt is None else dt, "dt")
    duration = positive_time(scenario.duration if duration is None else duration, "duration")
    steps = whole_multiple(duration, dt, "duration", "dt")
    if log_period is None:
        log_period = dt if scenario.log_period is None else scenario.log_period
    period = positive_time(log_period, "log_period")
    every = whole_multiple(period, dt, "log_period", "dt")
    substeps = scenario.substeps if substeps is None else substeps
    substeps = check_scalar(substeps, "substeps", integer=True, minimum=1, maximum=MAX_SUBSTEPS)
    return RunTiming(mode, dt, duration, steps, period, every, substeps)
