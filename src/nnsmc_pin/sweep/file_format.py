"""The sweep-spec file format, :data:`SWEEP_SCHEMA`, and the site's reference of both formats."""

from __future__ import annotations

from typing import Any

import numpy as np

from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.plant.measurement import MEASUREMENT_SCHEMA
from nnsmc_pin.scenario.file_format import SCENARIO_SCHEMA
from nnsmc_pin.schema import (
    REQUIRED,
    Invalid,
    Key,
    Kind,
    OpenTable,
    Table,
    array,
    integer,
    markdown,
    number,
    text,
)
from nnsmc_pin.sweep.axes import AXES, AXIS_DOCS, AXIS_UNITS, POSITIVE_AXES

REGISTERED = "registered"
"""``controllers = "registered"``: every registered controller, in the registry's order."""


def _names() -> Kind:
    def convert(value: Any) -> list[str]:
        if value == REGISTERED:
            return list(CONTROLLERS)
        if not isinstance(value, list) or not value or not all(isinstance(n, str) for n in value):
            raise Invalid(
                f"must be a non-empty list of controller names or labels, or {REGISTERED!r} for "
                f"every registered controller, got {value!r}"
            )
        return value

    return Kind(f'list of strings, or "{REGISTERED}"', convert)


def _axis(axis: str) -> Kind:
    """The values of a grid axis: a number or a list, > 0 for the factors and >= 0 otherwise."""
    positive = axis in POSITIVE_AXES
    entries = array(1, minimum=None if positive else 0.0, positive=positive, scalar=True)

    def convert(value: Any) -> tuple[float, ...]:
        return tuple(float(v) for v in np.atleast_1d(entries.convert(value)))

    return Kind("number or list of numbers", convert)


_ANY_TABLE = OpenTable(Kind("value", lambda value: value), describe="key")

SWEEP_MEASUREMENT_SCHEMA = Table(
    tuple(key for key in MEASUREMENT_SCHEMA.keys if key.name not in ("position_noise", "seed")),
    "Base encoder options of every run (position_noise is a grid axis, the seed is derived).",
)

SWEEP_SCHEMA = Table(
    (
        Key("name", text(), None, doc="sweep name", default_doc="the file's stem"),
        Key("description", text(), "", doc="one line of text"),
        Key(
            "scenario",
            text(),
            REQUIRED,
            doc="base scenario: a bundled name or a TOML path (relative to this file)",
        ),
        Key(
            "duration", number(positive=True), None, "s", "simulated time of each run", "the scenario's"
        ),
        Key("seed", integer(0), 0, doc="master seed of the noise"),
        Key("repeats", integer(1), 1, doc="noise realizations per grid point"),
        Key(
            "controllers",
            _names(),
            ["pd", "pdg", "smc", "nnsmc"],
            doc='controller names or variant labels; "registered" for every registered controller',
        ),
        Key(
            "grid",
            Table(
                tuple(
                    Key(
                        axis,
                        _axis(axis),
                        None,
                        AXIS_UNITS.get(axis, ""),
                        AXIS_DOCS[axis],
                        "the scenario's (1 for the factors, 0 for the noise)",
                    )
                    for axis in AXES
                ),
                "The axes of the product.",
            ),
            {},
        ),
        Key("measurement", SWEEP_MEASUREMENT_SCHEMA, None, doc="base encoder options"),
        Key(
            "gains",
            OpenTable(
                _ANY_TABLE,
                describe="label",
                doc="Gain overrides by controller label, the keys of that controller's "
                "`[controllers.NAME]`; `nnsmc` also takes `learning_rate_scale`, "
                "`slope_rate_scale` and `gain_rate_scale`.",
            ),
            {},
            doc="gain overrides by label",
        ),
        Key(
            "variants",
            OpenTable(
                _ANY_TABLE,
                describe="label",
                doc="New labels: `controller = NAME` (a registry name) and that controller's gains.",
            ),
            {},
            doc="new labels: `controller = NAME` and its gains",
        ),
    ),
    "A robustness sweep.",
)
"""The sweep-spec format."""


def format_reference() -> str:
    """The site's reference of the scenario and sweep formats, MyST Markdown, from the schemas.

    ``docs/reference/file-formats.md`` holds it between its markers (``tests/test_schema.py`` keeps it
    equal and rewrites it).
    """
    return (
        "## Scenario keys\n\n"
        + markdown(SCENARIO_SCHEMA).replace("### Top level", "### Top level of a scenario")
        + "\n## Sweep-spec keys\n\n"
        + markdown(SWEEP_SCHEMA).replace("### Top level", "### Top level of a sweep spec")
    )
