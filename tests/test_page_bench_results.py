"""The numbers of the bench's results page (docs/paper/hydraulic-bench.md): its sweep, its three loop
modes, the learning rates, valve mode's lag and the time below atmospheric pressure, held equal to
the runs that print them.

Each section of :mod:`nnsmc_pin.commands.pages` is one test, which fails with every value to write.
"""

from __future__ import annotations

import pytest
from page_checks import check_section, sections

PAGE = "paper/hydraulic-bench.md"


@pytest.mark.docs
@pytest.mark.parametrize("section", sections(PAGE))
def test_the_page_prints_what_the_runs_give(section):
    check_section(PAGE, section)
