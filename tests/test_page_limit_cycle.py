"""The numbers of the limit-cycle page (docs/paper/limit-cycle.md): the cycle, the limits of K, the
boxes, and the bench read three ways, held equal to the runs that print them.

Each section of :mod:`nnsmc_pin.commands.pages` is one test, which fails with every value to write.
"""

from __future__ import annotations

import pytest
from page_checks import check_section, sections

PAGE = "paper/limit-cycle.md"


@pytest.mark.docs
@pytest.mark.parametrize("section", sections(PAGE))
def test_the_page_prints_what_the_runs_give(section):
    check_section(PAGE, section)
