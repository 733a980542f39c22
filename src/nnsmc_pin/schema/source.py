"""Where a table came from: the TOML text that locates an error at a file and line, and name hints."""

from __future__ import annotations

import codecs
import difflib
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nnsmc_pin.exceptions import ConfigurationError, SchemaError

_WIDE_BOMS = (
    (codecs.BOM_UTF32_LE, "UTF-32"),
    (codecs.BOM_UTF32_BE, "UTF-32"),
    (codecs.BOM_UTF16_LE, "UTF-16"),
    (codecs.BOM_UTF16_BE, "UTF-16"),
)
"""Byte-order marks of the encodings a TOML file may not use (UTF-32 first: it starts like UTF-16)."""


def _line_column(data: bytes, offset: int) -> str:
    line = data.count(b"\n", 0, offset) + 1
    column = offset - (data.rfind(b"\n", 0, offset) + 1) + 1
    return f"line {line}, column {column}"


def toml_text(path: Path, what: str = "TOML file") -> str:
    """The text of a TOML file: UTF-8, with or without a byte-order mark.

    Args:
        path: The file.
        what: What the file is, for the messages, e.g. ``"scenario file"``.

    Raises:
        ConfigurationError: A folder, an unreadable file, a file in another encoding (UTF-16 from
            a Windows editor, Latin-1) or not text at all (a NUL byte); the message says which.
    """
    if path.is_dir():
        raise ConfigurationError(f"{path}: is a folder, not a {what}.")
    try:
        data = path.read_bytes()
    except OSError as e:
        raise ConfigurationError(f"{path}: cannot read the {what}: {e.strerror or e}.") from e
    save = f"a {what} is UTF-8 text (TOML); save it as UTF-8"
    for bom, encoding in _WIDE_BOMS:
        if data.startswith(bom):
            raise ConfigurationError(
                f"{path}: is {encoding} text (it starts with a {encoding} byte-order mark); {save}."
            )
    if b"\0" in data:
        where = _line_column(data, data.index(b"\0"))
        raise ConfigurationError(
            f"{path}: is not a text file (a NUL byte at {where}); a {what} is UTF-8 text (TOML)."
        )
    try:
        return data.decode("utf-8-sig")  # a byte-order mark (Notepad's "UTF-8 with BOM") is skipped
    except UnicodeDecodeError as e:
        raise ConfigurationError(
            f"{path}: is not UTF-8 text: byte 0x{data[e.start]:02x} at "
            f"{_line_column(data, e.start)} is not UTF-8 (Latin-1 or Windows-1252?); {save}."
        ) from e


def read_toml_file(path: Path, what: str = "TOML file") -> tuple[dict[str, Any], Source]:
    """Parse a TOML file; its tables and the :class:`Source` that locates errors in it.

    Raises:
        ConfigurationError: As :func:`toml_text`, or not valid TOML (with its line and column).
    """
    text = toml_text(path, what)
    try:
        return tomllib.loads(text), Source(path, text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigurationError(f"{path}: not a valid {what}: {e}.") from e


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
