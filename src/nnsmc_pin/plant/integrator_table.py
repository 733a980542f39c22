"""The ``[integrator]`` table of a scenario file: its schema, and the integrator it names.

The one place that knows every method (``dp45``, ``rk4``, ``ros2``), so that the integrators'
modules need not know each other.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.plant.dormand_prince import RESTARTS, DormandPrince45
from nnsmc_pin.plant.integrators import FixedStepRK4, Integrator
from nnsmc_pin.plant.rosenbrock import Rosenbrock2
from nnsmc_pin.schema import (
    REQUIRED,
    Key,
    Source,
    Table,
    Variant,
    array,
    check_value,
    choice,
    integer,
    number,
)

Vector = NDArray[np.float64]


INTEGRATORS = ("dp45", "rk4", "ros2")
"""Names accepted by :func:`integrator_from_table`."""


def _tolerances(method: str, rtol: float, atol: tuple[float, float], max_factor: float) -> Table:
    return Table(
        (
            Key("method", choice(*INTEGRATORS), method, doc="the integration method"),
            Key("rtol", number(positive=True), rtol, doc="relative tolerance"),
            Key(
                "atol",
                array(1, positive=True, scalar=True),
                list(atol),
                "rad, rad/s",
                "absolute tolerance: one number, or [positions, velocities]",
            ),
            Key("first_step", number(positive=True), None, "s", "first trial step", "automatic"),
            Key("min_step", number(positive=True), 1e-9, "s", "smallest step before failing"),
            Key("max_step", number(positive=True, finite=False), math.inf, "s", "largest step"),
            Key("safety", number(positive=True), 0.9, doc="factor on the optimal step"),
            Key("min_factor", number(positive=True), 0.2, doc="smallest step change factor"),
            Key("max_factor", number(positive=True), max_factor, doc="largest step change factor"),
            Key("max_rejections", integer(1), 50, doc="rejections in a row before failing"),
        )
        + (
            (Key("jacobian_every", integer(1), 10, doc="accepted steps per Jacobian refresh"),)
            if method == "ros2"
            else (
                Key(
                    "restart",
                    choice(*RESTARTS),
                    "at_jumps",
                    doc="restart at every control instant, or only where the torque or the "
                    "payload jumps (steps across the others, dense output there)",
                ),
            )
        ),
        f"{method.upper()} with error control.",
    )


INTEGRATOR_SCHEMA = Variant(
    "method",
    {
        "dp45": _tolerances("dp45", 1e-7, (1e-9, 1e-6), 10.0),
        "ros2": _tolerances("ros2", 1e-4, (1e-6, 1e-3), 5.0),
        "rk4": Table(
            (
                Key("method", choice(*INTEGRATORS), "rk4", doc="the integration method"),
                Key("step", number(positive=True), REQUIRED, "s", "the fixed step"),
            ),
            "Classical Runge-Kutta with a fixed step.",
        ),
    },
    "dp45",
    "Continuous-mode integrator.",
)
"""The ``[integrator]`` table: ``method`` and that method's options."""


def integrator_from_table(table: Mapping[str, object], source: Source | None = None) -> Integrator:
    """Build an integrator from a scenario's ``[integrator]`` table (:data:`INTEGRATOR_SCHEMA`).

    ``method = "dp45"`` (the default) takes the keyword arguments of :class:`DormandPrince45`,
    ``method = "ros2"`` those of :class:`~nnsmc_pin.plant.rosenbrock.Rosenbrock2`;
    ``method = "rk4"`` needs ``step`` [s].

    Raises:
        SchemaError: Unknown method or key, or an invalid value.
    """
    options = check_value(dict(table), INTEGRATOR_SCHEMA, source or Source(), (), "integrator")
    method = options.pop("method")
    if method == "rk4":
        return FixedStepRK4(options["step"])
    atol = np.asarray(options["atol"], dtype=float)
    options["atol"] = float(atol) if atol.ndim == 0 else tuple(float(x) for x in atol)
    if method == "ros2":
        return Rosenbrock2(**options)
    return DormandPrince45(**options)
