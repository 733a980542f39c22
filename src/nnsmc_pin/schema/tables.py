"""The structure of a schema: tables of keys, open tables of user-chosen names, tagged variants."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from nnsmc_pin.schema.kinds import Kind

REQUIRED: Any = type("Required", (), {"__repr__": lambda self: "required"})()
"""Default of a key that must be given."""


@dataclass(frozen=True)
class Key:
    """One entry of a table.

    Attributes:
        name: The key as written in the file.
        kind: Its check; a :class:`Table` for a sub-table.
        default: Value when absent; :data:`REQUIRED` when it must be given; None when the
            caller computes it (say how in ``default_doc``). A sub-table with a non-None default
            is validated as empty when absent, which fills in its defaults.
        unit: SI unit, e.g. ``"s"`` or ``"N m"``; empty for none.
        doc: One line of documentation.
        default_doc: How the default is found, when it is not a constant.
    """

    name: str
    kind: Kind | Table | OpenTable | Variant
    default: Any = None
    unit: str = ""
    doc: str = ""
    default_doc: str = ""


@dataclass(frozen=True)
class Table:
    """A table with a fixed set of keys; unknown keys are errors.

    Attributes:
        keys: Its keys, in documentation order.
        doc: What the table is for.
    """

    keys: tuple[Key, ...]
    doc: str = ""

    def key(self, name: str) -> Key:
        """The key called ``name``."""
        return next(key for key in self.keys if key.name == name)


@dataclass(frozen=True)
class OpenTable:
    """A table whose keys are names chosen by the user (controller labels, grid axes).

    Attributes:
        value: The check of every entry: a :class:`Kind` or a :class:`Table` per entry.
        names: The admissible names, or None for any.
        describe: What the names are, for messages and documentation.
        doc: What the table is for.
    """

    value: Kind | Table | OpenTable | Callable[[str], Kind | Table]
    names: tuple[str, ...] | None = None
    describe: str = "name"
    doc: str = ""


@dataclass(frozen=True)
class Variant:
    """A table whose keys depend on one of them, the tag (``kind``, ``method``).

    Attributes:
        tag: The tag key, e.g. ``"kind"``.
        tables: The schema of each tag value; each lists the tag itself among its keys.
        default: The tag's value when absent.
        doc: What the table is for.
    """

    tag: str
    tables: Mapping[str, Table]
    default: str
    doc: str = ""
