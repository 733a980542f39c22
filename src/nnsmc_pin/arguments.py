"""Argument types and the parser class of the ``nnsmc-pin`` command line.

Each type turns the text of one option into a value or raises :class:`argparse.ArgumentTypeError`,
so that a bad number is refused while parsing, before anything runs, as one line:
``nnsmc-pin: error: argument --duration: must be a positive number of seconds, got 'abc'``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import NoReturn

from nnsmc_pin.exceptions import RobotSourceError

PROG = "nnsmc-pin"
"""Name of the command, first word of every error line."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``nnsmc-pin: error: ...``, exit code 2.

    argparse prints the usage and then the error; the usage stays one ``--help`` away.
    """

    def error(self, message: str) -> NoReturn:  # noqa: D102
        self.exit(2, f"{PROG}: error: {message} (see `{self.prog} --help`)\n")

    def exit(self, status: int = 0, message: str | None = None) -> NoReturn:  # noqa: D102
        if message:
            sys.stderr.write(message)
        sys.exit(status)


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
    return value


def positive_seconds(text: str) -> float:
    """A finite time > 0 [s], e.g. ``--duration 2.5``."""
    value = _number(text, "a positive number of seconds")
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text!r}")
    return value


def non_negative_seconds(text: str) -> float:
    """A finite time >= 0 [s], e.g. ``--screenshot-time 0``."""
    value = _number(text, "a number of seconds >= 0")
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"must be a number of seconds >= 0, got {text!r}")
    return value


def positive_number(text: str) -> float:
    """A finite number > 0, e.g. ``--fps 10``."""
    value = _number(text, "a positive number")
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def _whole(text: str, minimum: int) -> int:
    what = f"a whole number >= {minimum}"
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """A whole number >= 1, e.g. ``--states 500`` or ``--workers 2``."""
    return _whole(text, 1)


def non_negative_int(text: str) -> int:
    """A whole number >= 0, e.g. ``--seed 0``."""
    return _whole(text, 0)


def robot_argument(text: str) -> Path | str:
    """A robot name (``ur5``) or the path of an existing file ending in ``.urdf``."""
    from nnsmc_pin.model.loading import robot_source

    try:
        source = robot_source(text)
    except RobotSourceError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    if isinstance(source, Path) and not source.is_file():
        raise argparse.ArgumentTypeError(f"no URDF file at {text!r}")
    return source
