"""The axes of a sweep's grid: their names, units and meaning.

A sweep is the Cartesian product of its axes, one run per point
(:class:`~nnsmc_pin.sweep.sweep_run.SweepRun`)::

    controllers x payload_mass x payload_step_time x mass_scale x length_scale
                x friction_scale x position_noise x supply_pressure_scale
                x bulk_modulus_scale x valve_bandwidth_scale x replicate

* ``payload_mass`` [kg] *scales* the scenario's payload profile so that its largest mass becomes
  ``payload_mass`` (every mass times ``payload_mass / max(masses)``); ``payload_step_time`` [s]
  *shifts* the whole profile in time so that its first change happens then. A sweep never
  replaces the profile: a ramp stays a ramp, a staircase a staircase.
* ``mass_scale`` and ``length_scale`` are errors of the *nominal* model (eq. 2), multiplying the
  scenario's ``[nominal]`` factors: the controller is built on the scaled model while the plant
  stays the true robot.
* ``friction_scale`` multiplies the plant's viscous and Coulomb coefficients.
* ``position_noise`` [rad] is the standard deviation of the encoder noise of
  :class:`~nnsmc_pin.plant.measurement.MeasurementModel`; the velocity the controller sees is
  its backward difference. ``replicate`` counts ``repeats`` noise realizations per point.
* ``supply_pressure_scale``, ``bulk_modulus_scale`` and ``valve_bandwidth_scale`` multiply the
  supply pressure ``p_s``, the bulk modulus ``beta`` and the servo valves' natural frequency of the
  scenario's ``[hydraulics]`` bench (issue 10). A scenario without one takes only 1. A run with a
  factor other than 1 drops fixed RK4 substeps: the bench's error-controlled steps follow it.
"""

from __future__ import annotations

from collections.abc import Sequence

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.validation import check_scalar

AXES: tuple[str, ...] = (
    "payload_mass",
    "payload_step_time",
    "mass_scale",
    "length_scale",
    "friction_scale",
    "position_noise",
    "supply_pressure_scale",
    "bulk_modulus_scale",
    "valve_bandwidth_scale",
)
"""Keys of the ``[grid]`` table, in the order of the product (after the controllers)."""

HYDRAULIC_AXES: tuple[str, ...] = (
    "supply_pressure_scale",
    "bulk_modulus_scale",
    "valve_bandwidth_scale",
)
"""The axes that scale the scenario's ``[hydraulics]`` bench; only 1 without one."""

RATE_SCALES = ("learning_rate_scale", "slope_rate_scale", "gain_rate_scale")
"""NNSMC pseudo-gains: factors on :func:`default_learning_rates` (all rows, the two slope rows
``lambda1, lambda2``, or the three gain rows ``k1, k2, k3``)."""

AXIS_UNITS = {"payload_mass": "kg", "payload_step_time": "s", "position_noise": "rad"}

AXIS_DOCS = {
    "payload_mass": "largest mass of the scenario's payload profile, which is scaled to it",
    "payload_step_time": "time of the profile's first change, which is shifted to it",
    "mass_scale": "nominal model masses / true masses, times the scenario's [nominal]",
    "length_scale": "nominal model link lengths / true lengths, times the scenario's [nominal]",
    "friction_scale": "factor on the plant's friction coefficients",
    "position_noise": "encoder noise std (> 0 switches on the encoder model)",
    "supply_pressure_scale": "factor on the [hydraulics] supply pressure p_s (hydraulic scenarios only)",
    "bulk_modulus_scale": "factor on the [hydraulics] bulk modulus beta (hydraulic scenarios only)",
    "valve_bandwidth_scale": "factor on the servo valves' natural frequency (hydraulic scenarios only)",
}

POSITIVE_AXES: tuple[str, ...] = ("mass_scale", "length_scale", *HYDRAULIC_AXES)
"""The factors, > 0; the other axes are >= 0."""


def check_axis(axis: str, values: Sequence[object]) -> tuple[float, ...]:
    """The values of the grid axis ``axis`` as floats, checked by :func:`check_scalar`.

    Raises:
        ConfigurationError: An unknown axis, no value, a value that is not a finite number, a
            factor <= 0 or another value < 0, or a value given twice.
    """
    if axis not in AXES:
        raise ConfigurationError(f"grid.{axis}: unknown axis; the axes are {list(AXES)}.")
    if not values:
        raise ConfigurationError(f"grid.{axis}: needs at least one value.")
    positive = axis in POSITIVE_AXES
    checked = tuple(
        check_scalar(
            value,
            f"grid.{axis}: values",
            positive=positive,
            minimum=None if positive else 0.0,
            unit=AXIS_UNITS.get(axis, ""),
        )
        for value in values
    )
    if len(set(checked)) != len(checked):
        raise ConfigurationError(
            f"grid.{axis}: values repeat, got {list(values)}. Give each value once."
        )
    return checked
