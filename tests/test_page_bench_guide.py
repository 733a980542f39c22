"""The numbers of the bench's guide (docs/guides/hydraulic-bench.md): its balances, the oil's air, the
torque loop's frequency response and the sampled loop, held equal to the runs that print them.

Each section of :mod:`nnsmc_pin.commands.pages` is one test, which fails with every value to write.
"""

from __future__ import annotations

import pytest
from page_checks import check_section, sections

PAGE = "guides/hydraulic-bench.md"


@pytest.mark.docs
@pytest.mark.parametrize("section", sections(PAGE))
def test_the_page_prints_what_the_runs_give(section):
    check_section(PAGE, section)
