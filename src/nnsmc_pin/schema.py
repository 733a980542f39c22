"""One validation vocabulary for the tables users write: scenarios, sweep specs and gain tables.

A schema is data: a :class:`Table` of :class:`Key` entries, each with a :class:`Kind` that checks and
converts a value, a unit, a default and a line of documentation. :func:`validate` applies a schema
to a parsed TOML table and fails on the first problem with a :class:`~nnsmc_pin.exceptions.SchemaError`
that names the key, its file and line, and for an unknown key the closest valid name. The same
schema writes the README's reference of the scenario format (:func:`markdown`), so the documented
keys are the accepted keys.

Why not msgspec or pydantic: the checks users need here are few (numbers that are not booleans,
per-joint vectors, choices, nested and open tables), the messages must carry TOML line numbers and
suggestions, and the schema doubles as documentation; one small module does all three without a
dependency.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nnsmc_pin.exceptions import SchemaError
from nnsmc_pin.validation import is_real, scalar_problem

REQUIRED: Any = type("Required", (), {"__repr__": lambda self: "required"})()
"""Default of a key that must be given."""


class Invalid(Exception):
    """Raised by a :class:`Kind` check with the reason; :func:`validate` adds where it happened."""


@dataclass(frozen=True)
class Kind:
    """How a value is checked and converted.

    Attributes:
        describe: The expected type, as the documentation and the error messages say it.
        convert: ``value -> converted value``; raises :class:`Invalid` with the reason.
    """

    describe: str
    convert: Callable[[Any], Any]


def _is_number(value: Any) -> bool:
    return is_real(value)


def _float(value: Any) -> float:
    try:
        return float(value)
    except OverflowError:
        raise Invalid(f"must be a number of at most 1.8e308, got {value!r}") from None


def number(minimum: float | None = None, positive: bool = False, finite: bool = True) -> Kind:
    """A real number (a boolean is not one), optionally ``>= minimum`` or ``> 0``.

    The rules are :func:`~nnsmc_pin.validation.check_scalar`'s, which constructors apply.
    """

    def convert(value: Any) -> float:
        problem = scalar_problem(value, minimum=minimum, positive=positive, finite=finite)
        if problem is not None:
            raise Invalid(f"{problem.reason}, got {value!r}")
        return float(value)

    bound = " > 0" if positive else "" if minimum is None else f" >= {minimum:g}"
    return Kind(f"number{bound}", convert)


def integer(minimum: int | None = None, maximum: int | None = None) -> Kind:
    """A whole number (not a boolean, not a float) in ``[minimum, maximum]`` where given.

    The rules are :func:`~nnsmc_pin.validation.check_scalar`'s, which constructors apply.
    """

    def convert(value: Any) -> int:
        problem = scalar_problem(value, integer=True, minimum=minimum, maximum=maximum)
        if problem is not None:
            raise Invalid(f"{problem.reason}, got {value!r}")
        return int(value)

    bounds = [f">= {minimum}"] * (minimum is not None) + [f"<= {maximum}"] * (maximum is not None)
    return Kind(" ".join(["integer", *bounds]), convert)


def text() -> Kind:
    """A string."""

    def convert(value: Any) -> str:
        if not isinstance(value, str):
            raise Invalid(f"must be a string, got {value!r}")
        return value

    return Kind("string", convert)


def flag() -> Kind:
    """A boolean, ``true`` or ``false``."""

    def convert(value: Any) -> bool:
        if not isinstance(value, bool):
            raise Invalid(f"must be true or false, got {value!r}")
        return value

    return Kind("boolean", convert)


def choice(*options: str) -> Kind:
    """One of a few strings."""

    def convert(value: Any) -> str:
        if value not in options:
            hint = _closest(value, options) if isinstance(value, str) else ""
            raise Invalid(f"must be one of {list(options)}, got {value!r}{hint}")
        return str(value)

    return Kind("one of " + ", ".join(f'"{option}"' for option in options), convert)


def array(
    ndim: int,
    minimum: float | None = None,
    positive: bool = False,
    scalar: bool = False,
    finite: bool = True,
    describe: str | None = None,
) -> Kind:
    """A list of numbers (``ndim`` 1) or a list of rows (``ndim`` 2) as a float array.

    Args:
        ndim: 1 or 2.
        minimum: Every entry ``>= minimum`` when given.
        positive: Every entry ``> 0``.
        scalar: Also accept one number (a 0-d array, broadcast by the caller).
        finite: Entries must be finite (``inf`` allowed when False; NaN never is).
        describe: Documentation of the type; generated when None.
    """

    def convert(value: Any) -> np.ndarray:
        if scalar and _is_number(value):
            values = np.asarray(_float(value))
        else:
            values = _nested_numbers(value, ndim)
            if values.size == 0:
                raise Invalid(f"must not be empty, got {value!r}")
        if np.isnan(values).any() or (finite and not np.isfinite(values).all()):
            raise Invalid(f"must be finite, got {value!r}")
        if positive and not (values > 0.0).all():
            raise Invalid(f"entries must be > 0, got {value!r}")
        if minimum is not None and not (values >= minimum).all():
            raise Invalid(f"entries must be >= {minimum:g}, got {value!r}")
        return values

    if describe is None:
        describe = "list of numbers" if ndim == 1 else "list of lists of numbers"
        if scalar:
            describe = f"number or {describe}"
    return Kind(describe, convert)


def _nested_numbers(value: Any, ndim: int) -> np.ndarray:
    shape = "a list of numbers" if ndim == 1 else "a list of equally long lists of numbers"
    if ndim == 1:
        if not isinstance(value, list) or not all(_is_number(x) for x in value):
            raise Invalid(f"must be {shape}, got {value!r}")
        return np.array([_float(x) for x in value], dtype=float)
    if not isinstance(value, list) or not all(isinstance(row, list) for row in value):
        raise Invalid(f"must be {shape}, got {value!r}")
    rows = [_nested_numbers(row, 1) for row in value]
    if not rows or not rows[0].size:
        raise Invalid(f"must not be empty, got {value!r}")
    if len({row.shape for row in rows}) > 1:
        raise Invalid(f"must be {shape} (rows of one length), got {value!r}")
    return np.array(rows, dtype=float).reshape(len(rows), -1)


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


@dataclass(frozen=True)
class Source:
    """The text a table was parsed from, to point errors at a file and a line.

    Attributes:
        path: The file, or None for a table built in Python.
        text: Its text; empty when unknown.
    """

    path: Path | None = None
    text: str = ""
    _lines: list[tuple[tuple[str, ...], str | None]] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        table: tuple[str, ...] = ()
        for line in self.text.splitlines():
            header = re.match(r"\s*\[\[?\s*([A-Za-z_][\w\-\.\"' ]*?)\s*\]\]?\s*(#.*)?$", line)
            key = re.match(r"\s*([A-Za-z0-9_\-\.\"']+)\s*=", line)
            if header:
                table = tuple(part.strip().strip("\"'") for part in header.group(1).split("."))
                self._lines.append((table, None))
            elif key:
                self._lines.append((table, key.group(1).strip("\"'")))
            else:
                self._lines.append((table, ""))

    def line_of(self, table: tuple[str, ...], key: str | None) -> int | None:
        """1-based line of ``key`` in ``[table]`` (of the header when ``key`` is None)."""
        for number, (where, name) in enumerate(self._lines, 1):
            if key is None and where == table and name is None:
                return number
            if key is not None and name is not None:
                full = where + tuple(name.split("."))
                if full == table + (key,):
                    return number
        if key is not None:  # a key in a sub-table header, e.g. [controllers.nnsmc]
            return self.line_of(table + (key,), None)
        return None

    def error(self, table: tuple[str, ...], key: str | None, message: str) -> SchemaError:
        """A :class:`SchemaError` located at ``key`` of ``[table]``."""
        where = ".".join(table + ((key,) if key else ()))
        line = self.line_of(table, key) if self.text else None
        place = "" if self.path is None else f"{self.path}:{line}: " if line else f"{self.path}: "
        label = where if key else f"[{where}]"
        return SchemaError(f"{place}{label}: {message}", self.path, line, where)


def closest(name: str, options: Any) -> str:
    """``"; did you mean 'x'?"`` for the option closest to ``name``, or ``""``."""
    return _closest(name, options)


def _closest(name: str, options: Any) -> str:
    match = difflib.get_close_matches(name, [str(option) for option in options], n=1, cutoff=0.6)
    return f"; did you mean {match[0]!r}?" if match else ""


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
                f"unknown {kind} {name!r}{_closest(name, known) or '.'} "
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
                    f"unknown {kind.describe} {entry!r}{_closest(entry, kind.names) or '.'} "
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


def markdown(schema: Table, prefix: str = "") -> str:
    """The reference of a schema as Markdown: a heading and a table of keys per (sub-)table."""
    title = f"`[{prefix}]`" if prefix else "Top level"
    lines = [f"#### {title}", ""]
    if schema.doc:
        lines += [schema.doc, ""]
    lines += ["| key | type | unit | default | meaning |", "|---|---|---|---|---|"]
    nested: list[tuple[str, Table | OpenTable | Variant]] = []
    for key in schema.keys:
        path = f"{prefix}.{key.name}" if prefix else key.name
        if isinstance(key.kind, (Table, OpenTable, Variant)):
            nested.append((path, key.kind))
            kind = "table"
        else:
            kind = key.kind.describe
        if key.default_doc:
            default = key.default_doc
        elif key.default is REQUIRED:
            default = "required"
        elif key.default is None:
            default = "none"
        elif isinstance(key.kind, (Table, Variant)):
            default = "see below"
        else:
            default = f"`{_toml(key.default)}`"
        meaning = key.doc or getattr(key.kind, "doc", "")
        lines.append(f"| `{key.name}` | {kind} | {key.unit or '-'} | {default} | {meaning} |")
    text = "\n".join(lines) + "\n"
    for path, sub in nested:
        if isinstance(sub, Table):
            text += "\n" + markdown(sub, path)
        elif isinstance(sub, Variant):
            text += f"\n#### `[{path}]`\n\n{sub.doc} The keys depend on `{sub.tag}` "
            text += f'(default `"{sub.default}"`).\n'
            for tag, table in sub.tables.items():
                body = markdown(table, path).split("\n", 2)[2]
                text += f'\n`{sub.tag} = "{tag}"`:\n\n{body}'
        else:
            names = f" Names: {', '.join(f'`{n}`' for n in sub.names)}." if sub.names else ""
            text += f"\n#### `[{path}]`\n\n{sub.doc}{names}\n"
            if isinstance(sub.value, Table):
                text += "\n" + markdown(sub.value, f"{path}.NAME").split("\n", 2)[2]
            elif isinstance(sub.value, Kind):
                text += f"\nEach entry: `NAME = {sub.value.describe}`.\n"
    return text


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(item) for item in value) + "]"
    if isinstance(value, float) and value.is_integer():
        return f"{value:.1f}"
    return str(value)
