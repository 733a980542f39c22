"""The most work one run or one sweep may ask for, refused with the estimate before anything runs.

A key or an argument that asks for more (a duration of 10^9 control periods, 10^7 RK4 steps per
period, a grid of 10^7 runs) would otherwise hang, or fill the disk, with no word on why. The bounds
are far above any bundled scenario or sweep (paper-sim: 4 * 10^4 periods; sweep-paper: 324 runs,
1.3 * 10^7 periods) and below what would take days.
"""

from __future__ import annotations

from nnsmc_pin.exceptions import WorkTooLargeError

MAX_PERIODS_PER_RUN = 10**8
"""Control periods of one run: 10^5 s at 1 kHz, at least minutes on the native engine."""

MAX_SUBSTEPS = 100_000
"""Fixed RK4 steps per control period of the torque sources (``substeps``)."""

MAX_CHECK_STATES = 10**6
"""Random states of ``check-model --states`` (each is compared by every check; 500 by default)."""

MAX_SWEEP_RUNS = 10**6
"""Runs of one sweep (controllers x grid points x repeats)."""

MAX_SWEEP_PERIODS = 10**10
"""Control periods of one sweep, all its runs together: about 770 times the bundled sweep-paper."""


def check_work(estimate: float, maximum: float, unit: str, what: str, fix: str) -> None:
    """Refuse ``estimate`` ``unit`` of work above ``maximum``, saying what asked for it and the fix.

    Args:
        estimate: The work asked for.
        maximum: The most that is taken.
        unit: What is counted, e.g. ``"control periods"``.
        what: What asks for it, e.g. ``"duration = 1e9 s at dt = 0.001 s"``.
        fix: How to ask for less.

    Raises:
        WorkTooLargeError: ``estimate > maximum``.
    """
    if estimate > maximum:
        raise WorkTooLargeError(
            f"{what} asks for {estimate:.3g} {unit}, more than the {maximum:.3g} taken on; {fix}",
            estimate,
            maximum,
            unit,
        )
