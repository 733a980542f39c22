"""One validation vocabulary for the tables users write: scenarios, sweep specs and gain tables.

A schema is data: a :class:`Table` of :class:`Key` entries, each with a :class:`Kind` that checks and
converts a value, a unit, a default and a line of documentation. :func:`validate` applies a schema
to a parsed TOML table and fails on the first problem with a :class:`~nnsmc_pin.exceptions.SchemaError`
that names the key, its file and line, and for an unknown key the closest valid name. The same
schema writes the site's reference of the scenario format (:func:`markdown`,
docs/reference/file-formats.md), so the documented keys are the accepted keys.

Why not msgspec or pydantic: the checks users need here are few (numbers that are not booleans,
per-joint vectors, choices, nested and open tables), the messages must carry TOML line numbers and
suggestions, and the schema doubles as documentation; one small package does all three without a
dependency.
"""

from nnsmc_pin.schema.checking import check_value, validate
from nnsmc_pin.schema.documentation import markdown
from nnsmc_pin.schema.kinds import Invalid, Kind, array, choice, flag, integer, number, text
from nnsmc_pin.schema.source import Source, closest, read_toml_file, toml_text
from nnsmc_pin.schema.tables import REQUIRED, Key, OpenTable, Table, Variant

__all__ = [
    "REQUIRED",
    "Invalid",
    "Key",
    "Kind",
    "OpenTable",
    "Source",
    "Table",
    "Variant",
    "array",
    "check_value",
    "choice",
    "closest",
    "flag",
    "integer",
    "markdown",
    "number",
    "read_toml_file",
    "text",
    "toml_text",
    "validate",
]
