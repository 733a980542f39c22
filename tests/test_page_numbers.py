"""The page checker itself (:mod:`nnsmc_pin.commands.pages.numbers`): it finds quotes and table
rows, fails on one changed digit with the value to write, and writes the values back."""

from __future__ import annotations

import pytest

from nnsmc_pin.commands.pages.numbers import Quote, Table, cached, differences, rewrite

PAGE = """# A page

SMC chatters only 1.04-1.57 times
more than **NNSMC** (see below).

## The table

| controller | joint 1 | joint 2 | note |
|---|---:|---:|---|
| `pd` (plain) | 0.2824 | **66.1857** | the page's own |
| `smc`, eq. (14) | 0.0806 | 3.3515 | |
"""

ITEMS = [
    Quote("chatters only {}-{} times more", ("1.04", "1.57")),
    Table(
        "| controller | joint 1",
        (("pd", ("0.2824", "66.1857")), ("smc", ("0.0806", "3.3515"))),
        after="## The table",
    ),
]


def test_a_page_that_prints_the_runs_values_passes():
    assert differences(PAGE, ITEMS) == []
    assert rewrite(PAGE, ITEMS) == PAGE


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("1.57 times", "1.58 times", "run:  'chatters only 1.04-1.57 times more'"),
        ("**66.1857**", "**66.1858**", "page: 0.2824 | 66.1858\n  run:  0.2824 | 66.1857"),
        ("| 0.0806 |", "| 0.0816 |", "row 'smc'"),
    ],
)
def test_one_changed_digit_fails_with_the_value_to_write(old, new, message):
    page = PAGE.replace(old, new)
    wrong = differences(page, ITEMS)
    assert len(wrong) == 1 and message in wrong[0], wrong
    assert rewrite(page, ITEMS) == PAGE, "writing restores the page, emphasis and line break kept"


def test_a_missing_or_repeated_quote_is_reported_not_guessed():
    twice = PAGE + "\nchatters only 1.04-1.57 times more\n"
    assert "found 2 times" in differences(twice, ITEMS[:1])[0]
    assert "found 0 times" in differences("nothing", ITEMS[:1])[0]
    with pytest.raises(ValueError, match="2 times"):
        rewrite(twice, ITEMS[:1])
    assert "no row 'asmc'" in differences(PAGE, [Table("| controller |", (("asmc", ("1",)),))])[0]


def test_a_quote_needs_one_value_per_slot():
    with pytest.raises(ValueError, match="2 slots for 1 values"):
        Quote("{}-{} times", ("1",))


def test_the_cache_returns_what_was_computed_and_keys_on_the_inputs(tmp_path, monkeypatch):
    monkeypatch.setenv("NNSMC_PIN_CACHE", str(tmp_path))
    calls = []

    def compute():
        calls.append(1)
        return ITEMS

    assert cached("x", compute, inputs=1) == ITEMS
    assert cached("x", compute, inputs=1) == ITEMS and len(calls) == 1, "second call from the cache"
    cached("x", compute, inputs=2)
    assert len(calls) == 2, "other inputs, another key"
    for path in (tmp_path / "pages").iterdir():
        path.write_text("{damaged")
    assert cached("x", compute, inputs=1) == ITEMS and len(calls) == 3, "a damaged entry is recomputed"
