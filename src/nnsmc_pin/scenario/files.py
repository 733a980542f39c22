"""Where scenario files are: the bundled ones by name, a path of your own, and reading TOML."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.resources import scenario_dir
from nnsmc_pin.schema import Source, read_toml_file


def bundled_scenarios() -> list[str]:
    """Names of the scenarios that ship with the package."""
    return sorted(path.stem for path in scenario_dir().glob("*.toml") if "sweep" not in path.stem)


def scenario_path(name_or_path: str | os.PathLike[str]) -> Path:
    """The file of a bundled scenario name, or of a path.

    A string ending in ``.toml`` (or a path object) is a file; any other string is a bundled name,
    never a file of that name in the current folder.

    Raises:
        ConfigurationError: Not a bundled name, or not an existing file.
    """
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise ConfigurationError(
            f"A scenario is a bundled name or a TOML path, got {name_or_path!r} "
            f"({type(name_or_path).__name__}); bundled: {bundled_scenarios()}."
        )
    text_ = os.fspath(name_or_path)
    if isinstance(name_or_path, str) and not text_.endswith(".toml"):
        bundled = scenario_dir() / f"{text_}.toml"  # a name is a name, whatever is on disk
        if "/" not in text_ and bundled.is_file():
            return bundled
        raise ConfigurationError(
            f"No bundled scenario {text_!r} (bundled: {bundled_scenarios()}); a scenario file "
            "is a path ending in .toml."
        )
    path = Path(name_or_path)
    if path.is_dir():
        inside = sorted(p.name for p in path.glob("*.toml"))
        files = f"one of the .toml files in it ({', '.join(inside[:5])})" if inside else "a .toml file"
        raise ConfigurationError(
            f"{str(path)!r} is a folder, not a scenario file: pass the path of {files}, or a "
            f"bundled name {bundled_scenarios()}."
        )
    if not path.is_file():
        raise ConfigurationError(f"No scenario file {str(path)!r}: it does not exist.")
    return path


def read_toml(path: Path, what: str = "scenario file") -> tuple[dict[str, Any], Source]:
    """Parse a TOML file; its tables and the :class:`Source` that locates errors in it.

    Args:
        path: The file.
        what: What it is, for the messages: ``"scenario file"``, ``"sweep spec"``.

    Raises:
        ConfigurationError: A folder, an unreadable file, not UTF-8 text (UTF-16, Latin-1, binary),
            or invalid TOML; see :func:`nnsmc_pin.schema.toml_text`.
    """
    return read_toml_file(path, what)
