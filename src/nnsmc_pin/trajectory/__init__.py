"""Joint-space reference trajectories q_d(t), with their first two derivatives.

Two kinds: the paper's sinusoids (:class:`SinusoidalReference`, eq. 44-45) and references as data
(:class:`SplineReference`), a piecewise polynomial built from waypoints, from sampled positions
(with or without velocities and accelerations), or from a table file (:func:`load_reference_table`).
The native kernel's ``trajectory.hpp`` evaluates both with the same floating-point operations.
"""

from nnsmc_pin.trajectory.sample import ReferenceSample
from nnsmc_pin.trajectory.sinusoid import SinusoidalReference, SinusoidSpec
from nnsmc_pin.trajectory.spline import PiecewisePolynomialSpec, SplineReference
from nnsmc_pin.trajectory.tables import TABLE_KEYS, load_reference_table, reference_table

__all__ = [
    "PiecewisePolynomialSpec",
    "ReferenceSample",
    "SinusoidSpec",
    "SinusoidalReference",
    "SplineReference",
    "TABLE_KEYS",
    "load_reference_table",
    "reference_table",
]
