"""The documentation pages' numbers, each from the run that prints it (issue 26 §1).

A page of ``docs/`` whose tables and text quote results has a module here that computes them:
:mod:`.results` (``paper/results.md``), :mod:`.bench_results` (``paper/hydraulic-bench.md``),
:mod:`.limit_cycle_page` (``paper/limit-cycle.md``) and :mod:`.bench_guide`
(``guides/hydraulic-bench.md``). Each has :data:`SECTIONS`: functions that run the studies and
commands of :mod:`nnsmc_pin.studies` and :mod:`nnsmc_pin.sweep` and return the page's items
(:mod:`.numbers`), each saying beside it which scenario, engine and dynamics produced it.

``python -m nnsmc_pin.commands.pages`` prints where the pages differ from the runs;
``--write`` writes the runs' values into them (``tests/test_page_*.py`` hold them equal).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NamedTuple

from nnsmc_pin.commands.pages.numbers import Item, cached, differences, is_cached, rewrite


class Section(NamedTuple):
    """A part of a page's numbers: what computes them, and whether that takes long (> 20 s)."""

    compute: Callable[[], list[Item]]
    long: bool = False


def pages() -> dict[str, dict[str, Section]]:
    """Every held page (its path under ``docs/``) and its sections by name."""
    from nnsmc_pin.commands.pages import bench_guide, bench_results, limit_cycle_page, results

    return {
        "paper/results.md": results.SECTIONS,
        "paper/hydraulic-bench.md": bench_results.SECTIONS,
        "paper/limit-cycle.md": limit_cycle_page.SECTIONS,
        "guides/hydraulic-bench.md": bench_guide.SECTIONS,
    }


def _cache_name(page: str, name: str) -> str:
    module = pages()[page][name].compute.__module__.rsplit(".", 1)[-1]
    return f"{module}:{name}"


def section_items(page: str, name: str) -> list[Item]:
    """The items of one section of ``page``, from the cache when this code computed them."""
    return cached(_cache_name(page, name), pages()[page][name].compute)


def section_cached(page: str, name: str) -> bool:
    """Whether :func:`section_items` would read ``page``'s section ``name`` from the cache."""
    return is_cached(_cache_name(page, name))


def page_differences(docs: Path, page: str, names: Sequence[str] | None = None) -> list[str]:
    """Where ``docs/page`` differs from its sections' runs (all sections unless ``names``)."""
    text = (docs / page).read_text(encoding="utf-8")
    wrong = []
    for name in names or list(pages()[page]):
        wrong += [f"[{page}, {name}] {line}" for line in differences(text, section_items(page, name))]
    return wrong


def write_page(docs: Path, page: str, names: Sequence[str] | None = None) -> bool:
    """Write the runs' values of ``names`` (all sections) into ``docs/page``; whether it changed."""
    path = docs / page
    text = path.read_text(encoding="utf-8")
    new = text
    for name in names or list(pages()[page]):
        new = rewrite(new, section_items(page, name))
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text
