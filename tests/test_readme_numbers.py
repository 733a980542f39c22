"""The README's numbers, regenerated from runs: its headline table and its Quickstart printout.

The runs are those the README's commands make (``compare`` on ``paper-sim``, 40 s, here with the
eight controllers of the table, on the engine and dynamics a user gets by default). A number that a
change of the code moves fails here with the value to write; the site's results page holds the
same table, which ``tests/test_docs_site.py`` holds equal to the README's; the site's other numbers
are held by ``tests/test_page_*.py``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from nnsmc_pin.commands.report import format_metrics
from nnsmc_pin.metrics import metrics_rows
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.studies.experiment import run_comparison

README = Path(__file__).resolve().parents[1] / "README.md"
TABLE_ROW = re.compile(r"^\| `(\w+)`[^|]*\|(.*)\|\s*$")


@pytest.fixture(scope="module")
def paper_sim_rows():
    """Metric rows of every controller the README's headline table lists, as compare computes them."""
    scenario = load_scenario("paper-sim")
    names = [name for name, _ in headline_table()]
    results = run_comparison(scenario, names)
    return metrics_rows(results.values(), windows=scenario.windows)


def headline_table() -> list[tuple[str, list[str]]]:
    """``(controller, [joint 1, joint 2, joint 3] as printed)`` of the README's comparison table."""
    text = README.read_text(encoding="utf-8")
    section = text.split("## The paper's comparison", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in section.splitlines():
        match = TABLE_ROW.match(line)
        if match:
            cells = [cell.strip().strip("*") for cell in match.group(2).split("|")]
            rows.append((match.group(1), cells))
    assert len(rows) >= 4, "the README's comparison table was not found"
    return rows


def test_the_headline_table_is_what_the_runs_give(paper_sim_rows):
    after = {(row.controller, row.joint): row for row in paper_sim_rows if row.window == "after"}
    wrong = []
    for name, cells in headline_table():
        for joint, printed in enumerate(cells, start=1):
            value = f"{math.degrees(after[name, joint].rmse):.4f}"
            if value != printed:
                wrong.append(f"{name} joint {joint}: README {printed}, the run {value}")
    assert not wrong, "README's headline table differs from the runs:\n" + "\n".join(wrong)


def test_the_quickstart_printout_is_what_compare_prints(paper_sim_rows):
    text = README.read_text(encoding="utf-8")
    block = text.split("Its lines for the window after the payload step:", 1)[1].split("```")[1]
    printed = [line for line in block.strip().splitlines()]
    header, *lines = printed
    table = format_metrics(paper_sim_rows).splitlines()
    assert header == table[0]
    for line in lines:
        controller, joint, window = line.split()[:3]
        expected = [row for row in table[2:] if row.split()[:3] == [controller, joint, window]]
        assert expected == [line], f"README prints\n{line}\ncompare prints\n{expected}"

