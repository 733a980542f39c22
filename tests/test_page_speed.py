"""``docs/speed.md`` quotes machine timings, which no test can hold equal: it says so, and every
section of it that quotes a number names the benchmark script that prints it, which exists."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "speed.md"


@pytest.mark.docs
def test_every_section_with_numbers_names_an_existing_benchmark():
    text = PAGE.read_text(encoding="utf-8")
    assert "machine timing" in text, "the page must say its numbers are machine timings"
    sections = re.split(r"^## ", text, flags=re.M)[1:]
    assert len(sections) >= 2, "the page's sections were not found"
    for section in sections:
        title = section.splitlines()[0]
        scripts = re.findall(r"benchmarks/\w+\.py", section)
        if re.search(r"\d+(\.\d+)? ?(s|µs|us|x|runs/s|GB)\b", section):
            assert scripts, f"section {title!r} quotes timings but names no benchmarks/*.py"
        missing = [s for s in scripts if not (ROOT / s).is_file()]
        assert not missing, f"section {title!r} names missing scripts {missing}"
