"""What the page tests share: a page's section against the runs, with the value to write.

A long section (minutes of runs) is checked from the cache that ``python -m
nnsmc_pin.commands.pages`` (or an earlier test run) filled for this very code; with a cold cache it
is computed only when ``NNSMC_PIN_PAGES_FULL=1``, else skipped with that hint.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from nnsmc_pin.commands.pages import page_differences, pages, section_cached

DOCS = Path(__file__).resolve().parents[1] / "docs"


def sections(page: str) -> list[object]:
    """The page's sections as test parameters, the long ones marked slow."""
    return [
        pytest.param(name, marks=pytest.mark.slow) if section.long else name
        for name, section in pages()[page].items()
    ]


def check_section(page: str, name: str) -> None:
    """Fail with every number of ``page``'s section ``name`` that differs from its run."""
    section = pages()[page][name]
    full = os.environ.get("NNSMC_PIN_PAGES_FULL") == "1"
    if section.long and not full and not section_cached(page, name):
        pytest.skip(
            f"{page}, {name}: minutes of runs and not in the cache; NNSMC_PIN_PAGES_FULL=1 computes "
            "them (or `python -m nnsmc_pin.commands.pages`)"
        )
    wrong = page_differences(DOCS, page, [name])
    assert not wrong, (
        f"docs/{page} differs from the runs; write the run's values (all of them at once: "
        "`python -m nnsmc_pin.commands.pages --write`):\n" + "\n".join(wrong)
    )
