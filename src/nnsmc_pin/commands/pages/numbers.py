"""A page's numbers as the runs print them: quotes in its text, its tables, and a cache of long runs.

A :class:`Quote` is a phrase of the page with its numbers as slots (``"chatters {} times more"``)
and the values the run gives for them; a :class:`Table` is a markdown table, found on the page by
its header line. :func:`differences` says where a page differs from its items, with the value to
write; :func:`rewrite` writes the values into the page, changing nothing else (the text around a
quote, its line breaks and a table's emphasis are the page's).

:func:`cached` keeps a section's items under ``$NNSMC_PIN_CACHE/pages`` (else the user's cache
folder), keyed on the installed package's files (sources, kernel libraries, data) and the section's
name and inputs: a change of the code is a new key, so a cached value is the one the code gives.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import re
from collections.abc import Callable, Sequence
from pathlib import Path

NUMBER = r"[-+]?(?:\d+(?:,\d{3})*(?:\.\d+)?|\.\d+)(?:e[-+]?\d+)?"
"""A number as the pages print it: ``12``, ``0.0438``, ``5.752e+04``, ``20,000``."""


def sci(value: float, digits: int = 1) -> str:
    """``value`` in the pages' scientific notation: ``2.6e-7``, ``5.11e10`` (no ``+``, no padding)."""
    mantissa, exponent = f"{value:.{digits}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


@dataclasses.dataclass(frozen=True)
class Quote:
    """A phrase of a page whose numbers come from a run.

    Attributes:
        template: The phrase with ``{}`` where each number stands (one space matches any run of
            white space on the page, so a phrase may wrap).
        values: The numbers as the run prints them, one per ``{}``.
        source: What printed them: the study or command, its scenario, engine and dynamics.
    """

    template: str
    values: tuple[str, ...]
    source: str = ""

    def __post_init__(self) -> None:
        if self.template.count("{}") != len(self.values):
            raise ValueError(
                f"quote {self.template!r} has {self.template.count('{}')} slots for "
                f"{len(self.values)} values {self.values}: give one value per '{{}}'"
            )

    def pattern(self) -> re.Pattern[str]:
        """The phrase as a pattern, a group per number, any white space where it has a space."""
        pieces = [r"\s+".join(map(re.escape, re.split(r"\s+", p))) for p in self.template.split("{}")]
        text = f"({NUMBER})".join(pieces)
        return re.compile(text)

    def expected(self) -> str:
        """The phrase with the run's numbers."""
        return self.template.format(*self.values)


@dataclasses.dataclass(frozen=True)
class Table:
    """Rows of a markdown table of a page whose cells come from a run.

    The page's table is the first after the phrase ``after`` whose header line starts with
    ``header``; a row is found by its key, the text of its first ``keys`` cells (an empty key cell
    repeats the one above, a cell's first ``code`` span is its key, so a row's label may say more),
    and its next cells are compared. Columns beyond the run's are the page's own.

    Attributes:
        header: The start of the table's header line, e.g. ``"| controller | joint 1"``.
        rows: ``(key, cells)`` per row, the cells as the run prints them.
        after: A phrase of the page before the table ("" for the page's start).
        keys: How many leading cells make a row's key.
        source: What printed them: the study or command, its scenario, engine and dynamics.
    """

    header: str
    rows: tuple[tuple[str, tuple[str, ...]], ...]
    after: str = ""
    keys: int = 1
    source: str = ""


Item = Quote | Table


def _plain(cell: str) -> str:
    return cell.replace("**", "").strip()


def _key(cell: str) -> str:
    code = re.search(r"`([^`]+)`", cell)
    return code.group(1) if code else _plain(cell)


def _cells(line: str) -> list[str]:
    return line.strip().strip("|").split("|")


def _table_rows(lines: list[str], table: Table) -> dict[str, tuple[int, list[str]]] | None:
    """The page's rows of ``table`` by key: ``(line index, cells)``, or None if it is not found."""
    text = "\n".join(lines)
    offset = text.find(table.after) if table.after else 0
    if offset < 0:
        return None
    first = text.count("\n", 0, offset)
    start = next(
        (i for i in range(first, len(lines)) if lines[i].strip().startswith(table.header)), None
    )
    if start is None:
        return None
    rows: dict[str, tuple[int, list[str]]] = {}
    key = [""] * table.keys
    index = start + 2
    while index < len(lines) and lines[index].lstrip().startswith("|"):
        cells = _cells(lines[index])
        key = [_key(c) or key[i] for i, c in enumerate(cells[: table.keys])]
        rows[" ".join(key)] = (index, cells)
        index += 1
    return rows


def differences(text: str, items: Sequence[Item]) -> list[str]:
    """Where ``text`` differs from ``items``, with the values to write; empty if nowhere.

    One message per quote or table row. ``**`` emphasis is not compared.
    """
    wrong = []
    lines = text.splitlines()
    for item in items:
        if isinstance(item, Table):
            found = _table_rows(lines, item)
            if found is None:
                wrong.append(f"no table {item.header!r} after {item.after!r} on the page")
                continue
            for key, cells in item.rows:
                if key not in found:
                    wrong.append(f"table {item.header!r}: no row {key!r}; the run: {cells}")
                    continue
                printed = [_plain(c) for c in found[key][1][item.keys : item.keys + len(cells)]]
                if printed != list(cells):
                    wrong.append(
                        f"table {item.header!r}, row {key!r}\n  page: {' | '.join(printed)}\n"
                        f"  run:  {' | '.join(cells)}" + (f"\n  ({item.source})" if item.source else "")
                    )
            continue
        matches = list(item.pattern().finditer(text))
        if len(matches) != 1:
            wrong.append(
                f"quote {item.template!r} found {len(matches)} times on the page (once expected); "
                f"the run's text: {item.expected()!r}"
            )
            continue
        if matches[0].groups() != item.values:
            wrong.append(
                f"page: {' '.join(matches[0].group(0).split())!r}\n  run:  {item.expected()!r}"
                + (f"\n  ({item.source})" if item.source else "")
            )
    return wrong


def _rewrite_cell(old: str, new: str) -> str:
    bold = old.strip().startswith("**") and old.strip().endswith("**") and old.count("**") == 2
    return f" **{new}** " if bold else f" {new} "


def rewrite(text: str, items: Sequence[Item]) -> str:
    """``text`` with every quote's numbers and every table's cells replaced by the runs'.

    A cell in bold stays in bold; emphasis on a part of a cell is dropped where the cell changes.

    Raises:
        ValueError: A quote is not on the page exactly once, or a table or row is not on it.
    """
    for item in items:
        if isinstance(item, Table):
            lines = text.split("\n")
            found = _table_rows(lines, item)
            if found is None:
                raise ValueError(f"no table {item.header!r} after {item.after!r}: add it by hand")
            for key, cells in item.rows:
                if key not in found:
                    raise ValueError(f"table {item.header!r} has no row {key!r}: add it by hand")
                index, page = found[key]
                span = slice(item.keys, item.keys + len(cells))
                if [_plain(c) for c in page[span]] == list(cells):
                    continue
                page[span] = [_rewrite_cell(o, n) for o, n in zip(page[span], cells, strict=True)]
                lines[index] = "|" + "|".join(page) + "|"
            text = "\n".join(lines)
            continue
        matches = list(item.pattern().finditer(text))
        if len(matches) != 1:
            raise ValueError(
                f"quote {item.template!r} is on the page {len(matches)} times: write "
                f"{item.expected()!r} once by hand"
            )
        match = matches[0]
        for group in range(len(item.values), 0, -1):  # from the end, so the spans stay valid
            text = text[: match.start(group)] + item.values[group - 1] + text[match.end(group) :]
    return text


@functools.cache
def code_key(module: str = "") -> str:
    """A digest of the installed package's files: its sources, kernel libraries and data.

    Of the page modules (this folder), only this file, the package's ``__init__`` and ``module``
    (a file name here) count: a change of one page's formatting leaves the other pages' entries.
    """
    import nnsmc_pin

    root = Path(nnsmc_pin.__file__).resolve().parent
    here = Path(__file__).resolve().parent
    own = {here / "numbers.py", here / "__init__.py", here / module}
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*")):
        if not path.is_file() or "__pycache__" in path.parts:
            continue
        if path.parent == here and path not in own:
            continue
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def cache_folder() -> Path:
    """``$NNSMC_PIN_CACHE/pages``, else ``$XDG_CACHE_HOME/nnsmc-pin/pages`` (``~/.cache``)."""
    explicit = os.environ.get("NNSMC_PIN_CACHE")
    if explicit:
        return Path(explicit).expanduser() / "pages"
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "nnsmc-pin" / "pages"


def _cache_key(name: str, inputs: object) -> str:
    module = name.split(":", 1)[0] + ".py" if ":" in name else ""
    text = json.dumps([name, repr(inputs), code_key(module)])
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def is_cached(name: str, inputs: object = None) -> bool:
    """Whether :func:`cached` has the items of ``name`` for this code and these inputs."""
    return (cache_folder() / f"{name.replace(':', '.')}-{_cache_key(name, inputs)}.json").is_file()


def cached(name: str, compute: Callable[[], list[Item]], inputs: object = None) -> list[Item]:
    """The items ``compute`` gives, from the cache when this code already computed them.

    ``name`` is ``"module:section"`` for a section of the page module ``module`` (see
    :func:`code_key`), else any name (every file of the package is then in the key).
    """
    path = cache_folder() / f"{name.replace(':', '.')}-{_cache_key(name, inputs)}.json"
    if path.is_file():
        try:
            stored = json.loads(path.read_text(encoding="utf-8"))
            return [
                Table(
                    i["header"],
                    tuple((key, tuple(cells)) for key, cells in i["rows"]),
                    i["after"],
                    i["keys"],
                    i["source"],
                )
                if "rows" in i
                else Quote(i["template"], tuple(i["values"]), i["source"])
                for i in stored
            ]
        except (OSError, ValueError, KeyError, TypeError):
            pass  # a damaged entry is computed again and overwritten
    items = compute()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f".{os.getpid()}.tmp")
        partial.write_text(json.dumps([dataclasses.asdict(i) for i in items]), encoding="utf-8")
        partial.replace(path)
    except OSError:
        pass  # an unwritable cache only costs the next run its time
    return items
