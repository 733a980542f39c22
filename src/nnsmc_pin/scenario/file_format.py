"""The scenario file format, :data:`SCENARIO_SCHEMA`: every key, its kind, unit and default.

The site's file-format reference (docs/reference/file-formats.md) is generated from it. Angles are
in degrees in the files (keys ending in ``_deg``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.plant.hydraulics.parameter_file import SCENARIO_HYDRAULICS_SCHEMA
from nnsmc_pin.plant.integrator_table import INTEGRATOR_SCHEMA
from nnsmc_pin.plant.measurement import MEASUREMENT_SCHEMA
from nnsmc_pin.plant.payload import INTERPOLATIONS
from nnsmc_pin.scenario.gain_tables import gain_table
from nnsmc_pin.schema import (
    REQUIRED,
    Invalid,
    Key,
    Kind,
    OpenTable,
    Table,
    Variant,
    array,
    choice,
    integer,
    number,
    text,
)

SIMULATION_MODES = ("sampled", "continuous")
"""How the controller meets the integrator, see :func:`nnsmc_pin.simulation.simulator.simulate`."""

_PER_JOINT = "number or list of one number per joint"


def _per_joint(minimum: float | None = None, positive: bool = False, finite: bool = True) -> Kind:
    return array(1, minimum, positive, scalar=True, finite=finite, describe=_PER_JOINT)


def _window(value: Any) -> tuple[float, float]:
    window = array(1, minimum=0.0, finite=False).convert(value)
    if window.shape != (2,) or not window[0] < window[1] or not np.isfinite(window[0]):
        raise Invalid(f"must be [start, stop] with 0 <= start < stop (stop may be inf), got {value!r}")
    return float(window[0]), float(window[1])


_SINUSOID = Table(
    (
        Key("kind", choice("sinusoid", "waypoints", "table"), "sinusoid", doc="the reference's kind"),
        Key("offset_deg", _per_joint(), REQUIRED, "deg", "offset of each joint, eq. (44)-(45)"),
        Key("amplitude_deg", _per_joint(), REQUIRED, "deg", "amplitude of each joint"),
        Key("period", _per_joint(positive=True), REQUIRED, "s", "period of each joint"),
        Key("phase_deg", _per_joint(), 0.0, "deg", "phase of each joint"),
    ),
    "`q_d = offset + amplitude sin(2 pi t / period + phase)` per joint.",
)
_WAYPOINTS = Table(
    (
        Key("kind", choice("sinusoid", "waypoints", "table"), "waypoints", doc="the reference's kind"),
        Key("times", array(1, minimum=0.0), REQUIRED, "s", "increasing times, the first 0"),
        Key("positions_deg", array(2), REQUIRED, "deg", "one row of joint positions per time"),
    ),
    "A clamped cubic spline through the waypoints: C2, zero velocity at both ends.",
)
_TABLE = Table(
    (
        Key("kind", choice("sinusoid", "waypoints", "table"), "table", doc="the reference's kind"),
        Key(
            "file",
            text(),
            REQUIRED,
            doc="CSV or npz of `t, q_d` [s, rad] (optional `v_d, a_d`), relative to the scenario file",
        ),
    ),
    "A recorded trajectory (:func:`~nnsmc_pin.trajectory.load_reference_table`): a quintic "
    "through `q_d, v_d, a_d` (C2), a cubic Hermite through `q_d, v_d` (C1: the acceleration "
    "jumps at the samples) or a not-a-knot cubic through `q_d` (C2).",
)

SCENARIO_SCHEMA = Table(
    (
        Key("name", text(), None, doc="scenario name", default_doc="the file's stem"),
        Key("description", text(), "", doc="one line of text"),
        Key(
            "robot",
            text(),
            "manipulator_3dof",
            doc="bundled robot name, or a path ending in `.urdf` (relative to the scenario file)",
        ),
        Key("duration", number(positive=True), REQUIRED, "s", "simulated time"),
        Key(
            "dt",
            number(positive=True),
            REQUIRED,
            "s",
            "control period: the controller's sampling and adaptation period",
        ),
        Key(
            "mode",
            choice(*SIMULATION_MODES),
            "sampled",
            doc="`sampled`: control law at dt with zero-order hold; `continuous`: control law at "
            "every integrator stage",
        ),
        Key(
            "dynamics",
            choice("generated", "pinocchio"),
            None,
            doc="rigid-body terms of the native engine: `generated` (Pinocchio's algorithms "
            "generated as C for the model, compiled on first use and cached) or `pinocchio` (its "
            "generic algorithms); unset: generated where it builds, else pinocchio with a warning",
        ),
        Key(
            "substeps",
            integer(1, 100_000),
            1,
            doc="RK4 steps per control period, sampled mode with torque sources only",
        ),
        Key(
            "log_period",
            number(positive=True),
            None,
            "s",
            "spacing of the logged samples, a multiple of dt",
            "dt",
        ),
        Key(
            "reference",
            Variant(
                "kind",
                {"sinusoid": _SINUSOID, "waypoints": _WAYPOINTS, "table": _TABLE},
                "sinusoid",
                "The joint reference q_d(t).",
            ),
            REQUIRED,
            doc="the joint reference",
        ),
        Key(
            "payload",
            Table(
                (
                    Key(
                        "times",
                        array(1, minimum=0.0),
                        [0.0],
                        "s",
                        "sample times of the mass profile, increasing, the first 0",
                    ),
                    Key("masses", array(1, minimum=0.0), [0.0], "kg", "payload mass at each time"),
                    Key(
                        "interpolation",
                        choice(*INTERPOLATIONS),
                        "previous",
                        doc="`previous`: steps (each mass holds until the next time); `linear`: ramps",
                    ),
                    Key(
                        "offset",
                        array(1),
                        [0.0, 0.0, 0.0],
                        "m",
                        "the payload's centre of mass in `frame`",
                    ),
                    Key(
                        "frame",
                        text(),
                        None,
                        doc="frame carrying the payload",
                        default_doc="the end effector",
                    ),
                    Key(
                        "inertia",
                        array(2),
                        None,
                        "kg m^2",
                        "rotational inertia about the centre of mass, in `frame` axes, at the "
                        "largest mass (scaled with the mass)",
                        "a point mass",
                    ),
                ),
                "The true payload, unknown to the controller. Masses change at control instants.",
            ),
            {},
        ),
        Key(
            "friction",
            Table(
                (
                    Key(
                        "viscous",
                        _per_joint(minimum=0.0),
                        0.0,
                        "N m s/rad",
                        "f1 of `tau_f = f1 qdot + f2 sign(qdot)`",
                    ),
                    Key("coulomb", _per_joint(minimum=0.0), 0.0, "N m", "f2"),
                ),
                "Joint friction of the plant, unknown to the controller.",
            ),
            {},
        ),
        Key(
            "nominal",
            Table(
                (
                    Key(
                        "mass_scale",
                        _per_joint(positive=True),
                        1.0,
                        doc="controller's model masses / true masses",
                    ),
                    Key(
                        "length_scale",
                        _per_joint(positive=True),
                        1.0,
                        doc="controller's model link lengths / true lengths",
                    ),
                    Key(
                        "payload",
                        number(minimum=0.0),
                        0.0,
                        "kg",
                        "payload mass the controller's model carries, placed as the true payload",
                    ),
                    Key(
                        "model",
                        text(),
                        None,
                        doc="a nominal model file (`nnsmc-pin identify`'s `nominal.toml`), relative "
                        "to the scenario file: its identified inertias replace the robot's before "
                        "the scales apply",
                        default_doc="the robot's own inertias",
                    ),
                ),
                "The controller's model error relative to the plant (eq. 2).",
            ),
            {},
        ),
        Key(
            "actuators",
            Table(
                (
                    Key(
                        "torque_limit",
                        _per_joint(positive=True, finite=False),
                        None,
                        "N m",
                        "largest deliverable torque (`inf`: none)",
                        "the URDF's effort limits",
                    ),
                    Key(
                        "rate_limit",
                        _per_joint(positive=True, finite=False),
                        None,
                        "N m/s",
                        "largest torque rate, sampled mode only",
                        "none",
                    ),
                ),
                "The plant applies `clip(tau_cmd)`; the logs keep `tau_cmd` and `tau`.",
            ),
            {},
        ),
        Key(
            "metrics",
            Table(
                (
                    Key(
                        "windows",
                        OpenTable(
                            Kind("[start, stop]", _window),
                            describe="window",
                            doc="Named windows `name = [start, stop]` [s]; `stop` may be `inf`. "
                            "Each must hold at least 100 logged samples of the run (0.1 s at 1 ms).",
                        ),
                        None,
                        "s",
                        "metric windows by name",
                        "whole run, before the first payload change, after the last",
                    ),
                ),
                "Windows of the tracking metrics.",
            ),
            {},
        ),
        Key(
            "measurement",
            MEASUREMENT_SCHEMA,
            None,
            doc="encoder model",
            default_doc="none: the controller reads the true state",
        ),
        Key(
            "integrator",
            INTEGRATOR_SCHEMA,
            None,
            doc="continuous-mode integrator",
            default_doc='`method = "dp45"`',
        ),
        Key(
            "hydraulics",
            SCENARIO_HYDRAULICS_SCHEMA,
            None,
            doc="the hydraulic plant (sampled mode)",
            default_doc="none: ideal torque sources",
        ),
        Key(
            "controllers",
            OpenTable(
                gain_table,
                tuple(CONTROLLERS),
                "controller",
                "Gain overrides of a controller over its Table 2 defaults: its constructor's "
                "keyword arguments.",
            ),
            {},
            doc="gains by controller name",
        ),
    ),
    "A closed-loop experiment.",
)
"""The scenario format: every key, its kind, unit and default."""
