"""A schema as Markdown: the site's reference of the file formats (documented keys = accepted keys)."""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from nnsmc_pin.schema.kinds import Kind
from nnsmc_pin.schema.tables import REQUIRED, OpenTable, Table, Variant


def markdown(schema: Table, prefix: str = "") -> str:
    """The reference of a schema as MyST Markdown: a heading and a table of keys per (sub-)table.

    The docstring roles of the schema's texts (``:func:`x```) become MyST roles (``{func}`x```), so
    that the documentation site links them.
    """
    return _ROLE.sub(r"{\1}`", _markdown(schema, prefix))


_ROLE = re.compile(r":(func|class|data|mod|meth|attr):`")


def _markdown(schema: Table, prefix: str) -> str:
    title = f"`[{prefix}]`" if prefix else "Top level"
    lines = [f"### {title}", ""]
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
            text += "\n" + _markdown(sub, path)
        elif isinstance(sub, Variant):
            text += f"\n### `[{path}]`\n\n{sub.doc} The keys depend on `{sub.tag}` "
            text += f'(default `"{sub.default}"`).\n'
            for tag, table in sub.tables.items():
                body = _markdown(table, path).split("\n", 2)[2]
                text += f'\n`{sub.tag} = "{tag}"`:\n\n{body}'
        else:
            names = f" Names: {', '.join(f'`{n}`' for n in sub.names)}." if sub.names else ""
            text += f"\n### `[{path}]`\n\n{sub.doc}{names}\n"
            if isinstance(sub.value, Table):
                text += "\n" + _markdown(sub.value, f"{path}.NAME").split("\n", 2)[2]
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
