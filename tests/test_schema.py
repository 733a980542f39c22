"""The validation vocabulary: its errors, and the site's format reference generated from it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from nnsmc_pin.exceptions import ConfigurationError, SchemaError
from nnsmc_pin.schema import REQUIRED, Key, Source, Table, array, choice, integer, number, validate
from nnsmc_pin.sweep.file_format import format_reference

REFERENCE = Path(__file__).resolve().parents[1] / "docs" / "reference" / "file-formats.md"
"""The site's page of the scenario and sweep-spec keys, generated between its two markers."""

SCHEMA = Table(
    (
        Key("dt", number(positive=True), REQUIRED, "s"),
        Key("steps", integer(1), 1),
        Key("mode", choice("a", "b"), "a"),
        Key("box", Table((Key("lower", array(1), [0.0]),)), {}),
    )
)


def test_defaults_fill_in_and_values_convert():
    values = validate({"dt": 1}, SCHEMA)
    assert values == {"dt": 1.0, "steps": 1, "mode": "a", "box": {"lower": [0.0]}}
    assert isinstance(values["dt"], float)


@pytest.mark.parametrize(
    "data, fragment",
    [
        ({"dt": True}, "must be a number"),
        ({"dt": 0.0}, "must be > 0"),
        ({"dt": 1.0, "steps": 2.0}, "must be an integer"),
        ({"dt": 1.0, "steps": True}, "must be an integer"),
        ({"dt": 1.0, "mode": "c"}, "must be one of ['a', 'b']"),
        ({"dt": 1.0, "bx": {}}, "unknown table 'bx'; did you mean 'box'?"),
        ({"dt": 1.0, "box": {"lowr": [1.0]}}, "box.lowr: unknown key 'lowr'; did you mean 'lower'?"),
        ({"dt": 1.0, "box": {"lower": [1.0, "x"]}}, "must be a list of numbers"),
        ({}, "missing required key 'dt'"),
    ],
)
def test_errors_name_the_key_and_the_fix(data, fragment):
    with pytest.raises(SchemaError) as info:
        validate(data, SCHEMA)
    assert fragment in str(info.value), str(info.value)
    assert isinstance(info.value, ConfigurationError)


def test_errors_carry_file_and_line():
    text = "dt = 1.0\n\n[box]\nlower = [1.0]\nlowest = 2.0\n"
    source = Source(Path("case.toml"), text)
    with pytest.raises(SchemaError) as info:
        validate({"dt": 1.0, "box": {"lower": [1.0], "lowest": 2.0}}, SCHEMA, source)
    assert info.value.line == 5 and str(info.value).startswith("case.toml:5: "), str(info.value)


def test_the_site_documents_every_key_of_the_formats():
    text = REFERENCE.read_text(encoding="utf-8")
    block = re.search(
        r"<!-- scenario-format:start -->\n(.*)<!-- scenario-format:end -->", text, re.DOTALL
    )
    assert block is not None, f"{REFERENCE} has no scenario-format block"
    assert block.group(1) == format_reference(), (
        f"{REFERENCE.name} is out of date; regenerate it with\n"
        "python -c 'from tests.test_schema import write_reference; write_reference()'"
    )


def test_the_reference_is_myst_with_one_heading_level_per_table():
    # The page's title is its only "#": a "####" under a "##" would fail the site's -W build.
    levels = [len(m[1]) for m in re.finditer(r"^(#+) ", format_reference(), re.MULTILINE)]
    assert set(levels) == {2, 3} and levels[0] == 2, levels
    assert ":func:`" not in format_reference() and "{func}`" in format_reference()


def write_reference() -> None:
    """Rewrite the site's generated block from the schemas."""
    text = REFERENCE.read_text(encoding="utf-8")
    start, end = "<!-- scenario-format:start -->\n", "<!-- scenario-format:end -->"
    head, rest = text.split(start)
    _, tail = rest.split(end)
    REFERENCE.write_text(head + start + format_reference() + end + tail, encoding="utf-8")
