"""Applying a schema to a parsed TOML table: :func:`validate` and :func:`check_value`."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from nnsmc_pin.schema.kinds import Invalid, Kind, choice
from nnsmc_pin.schema.source import Source, closest
from nnsmc_pin.schema.tables import REQUIRED, OpenTable, Table, Variant


def validate(
    data: Mapping[str, Any],
    schema: Table,
    source: Source | None = None,
    table: tuple[str, ...] = (),
) -> dict[str, Any]:
    """Check ``data`` against ``schema``; the converted values, defaults filled in.

    A key whose default is None and that is absent maps to None. Sub-tables are validated
    recursively; an absent sub-table is validated as empty (its defaults), unless its key's default
    is None, which keeps it None.

    Raises:
        SchemaError: An unknown key (with the closest valid name), a missing required key, or a
            value of the wrong type or range, located by file and line where possible.
    """
    source = source or Source()
    if not isinstance(data, Mapping):
        raise source.error(table, None, f"must be a table, got {data!r}")
    known = {key.name for key in schema.keys}
    for name in data:
        if name not in known:
            kind = "table" if isinstance(data[name], Mapping) else "key"
            raise source.error(
                table,
                name,
                f"unknown {kind} {name!r}{closest(name, known) or '.'} "
                f"Valid keys here: {sorted(known)}.",
            )
    values: dict[str, Any] = {}
    for key in schema.keys:
        if key.name not in data:
            if key.default is REQUIRED:
                raise source.error(table, None, f"missing required key {key.name!r} ({key.doc})")
            if isinstance(key.kind, (Table, Variant)) and key.default is not None:
                values[key.name] = check_value({}, key.kind, source, table, key.name)
            else:
                values[key.name] = key.default
            continue
        values[key.name] = check_value(data[key.name], key.kind, source, table, key.name)
    return values


def check_value(
    value: Any,
    kind: Kind | Table | OpenTable | Variant,
    source: Source,
    table: tuple[str, ...],
    name: str,
) -> Any:
    """Check one value of ``[table]`` at key ``name`` against its kind."""
    if isinstance(kind, Table):
        if not isinstance(value, Mapping):
            raise source.error(table, name, f"must be a table, got {value!r}")
        return validate(value, kind, source, table + (name,))
    if isinstance(kind, Variant):
        if not isinstance(value, Mapping):
            raise source.error(table, name, f"must be a table, got {value!r}")
        tag = check_value(
            value.get(kind.tag, kind.default), choice(*kind.tables), source, table + (name,), kind.tag
        )
        return validate({kind.tag: tag, **value}, kind.tables[tag], source, table + (name,))
    if isinstance(kind, OpenTable):
        if not isinstance(value, Mapping):
            raise source.error(table, name, f"must be a table, got {value!r}")
        entries = {}
        for entry, item in value.items():
            if kind.names is not None and entry not in kind.names:
                raise source.error(
                    table + (name,),
                    entry,
                    f"unknown {kind.describe} {entry!r}{closest(entry, kind.names) or '.'} "
                    f"Valid: {list(kind.names)}.",
                )
            check = (
                kind.value
                if isinstance(kind.value, (Kind, Table, OpenTable, Variant))
                else kind.value(entry)
            )
            entries[entry] = check_value(item, check, source, table + (name,), entry)
        return entries
    try:
        return kind.convert(value)
    except Invalid as e:
        raise source.error(table, name, f"{e}.") from None
