"""Where a table came from: the TOML text that locates an error at a file and line, and name hints."""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nnsmc_pin.exceptions import SchemaError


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
    match = difflib.get_close_matches(name, [str(option) for option in options], n=1, cutoff=0.6)
    return f"; did you mean {match[0]!r}?" if match else ""
