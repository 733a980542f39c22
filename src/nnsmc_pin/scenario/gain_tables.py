"""The controllers' gain tables of scenario and sweep files: their schema and their options.

A ``[controllers.NAME]`` table (a scenario) or ``[gains.LABEL]`` table (a sweep) may have the keyword
arguments of the controller's builder, :func:`~nnsmc_pin.controllers.registry.controller_parameters`;
their values are checked by building the controller once the robot is known.
"""

from __future__ import annotations

import inspect
from typing import Any

from nnsmc_pin.controllers.registry import CONTROLLERS, controller_parameters
from nnsmc_pin.controllers.weights import WeightBox
from nnsmc_pin.schema import REQUIRED, Invalid, Key, Kind, OpenTable, Source, Table, array, check_value


def _gain_value(flags: bool) -> Kind:
    """A gain as its constructor takes it: numbers, lists of numbers, strings, tables.

    Booleans only for a flag (``flags``), never in place of a number.
    """

    def convert(value: Any) -> Any:
        if not flags and _has_bool(value):
            raise Invalid(f"must be a number or numbers, not a boolean; got {value!r}")
        return value

    return Kind("as the constructor takes it", convert)


def _has_bool(value: Any) -> bool:
    if isinstance(value, bool):
        return True
    if isinstance(value, list):
        return any(_has_bool(item) for item in value)
    return False


def gain_table(name: str) -> Table:
    """The keys a ``[controllers.NAME]`` table may have: the gains of its configuration's builder.

    Their values are checked by building the controller once the robot is known.
    """
    keys = []
    annotations = inspect.signature(CONTROLLERS[name]).parameters
    for parameter in controller_parameters(name):
        if parameter == "box":
            kind: Kind | Table = WEIGHT_BOX_SCHEMA
        else:
            kind = _gain_value("bool" in str(annotations[parameter].annotation))
        keys.append(Key(parameter, kind, None))
    return Table(tuple(keys), f"Gains of {name}: {CONTROLLERS[name].summary}.")


WEIGHT_BOX_SCHEMA = Table(
    (
        Key(
            "lower",
            array(2),
            REQUIRED,
            doc="5 rows (lambda1, lambda2, k1, k2, k3) of per-joint lower bounds",
        ),
        Key("upper", array(2), REQUIRED, doc="5 rows of per-joint upper bounds"),
    ),
    "The NNSMC's weight box (:class:`~nnsmc_pin.controllers.adaptation.WeightBox`).",
)


GAINS_SCHEMA = OpenTable(gain_table, tuple(CONTROLLERS), "controller")
"""Gain tables by controller name, as ``[controllers]`` of a scenario or ``[gains]`` of a sweep."""


def check_gains(
    name: str, gains: dict[str, Any], source: Source, table: tuple[str, ...]
) -> dict[str, Any]:
    """Check the gain table of controller ``name`` at ``[table.name]`` against its constructor.

    Returns the entries given (a ``box`` stays a table, see :func:`constructor_options`).

    Raises:
        SchemaError: Unknown controller or key, with the closest valid name.
    """
    checked = check_value({name: gains}, GAINS_SCHEMA, source, table[:-1], table[-1])
    return gain_options(checked[name])


def gain_options(gains: dict[str, Any]) -> dict[str, Any]:
    """A checked gain table without the keys left at None (absent in the file)."""
    return {key: value for key, value in gains.items() if value is not None}


def constructor_options(gains: dict[str, Any]) -> dict[str, Any]:
    """A checked gain table as constructor keywords: a ``box`` table becomes a :class:`WeightBox`."""
    options = dict(gains)
    if isinstance(options.get("box"), dict):
        options["box"] = WeightBox(options["box"]["lower"], options["box"]["upper"])
    return options
