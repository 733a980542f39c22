"""The signals that stop a command: Ctrl-C (SIGINT), SIGTERM (a scheduler), SIGHUP (a closed terminal).

Inside :func:`stopping_on_signals`, SIGTERM and SIGHUP raise :class:`StopSignal` in the main thread,
a ``KeyboardInterrupt`` as Ctrl-C's, so that every command stops through the one path Ctrl-C takes
(the sweep stops its workers, the loops send STOP, nothing is left half-written) and ends with the
project's one line and exit code 128 + the signal's number.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

STOPPING = (signal.SIGTERM, signal.SIGHUP)
"""The signals turned into :class:`StopSignal`; SIGINT is Python's own ``KeyboardInterrupt``."""

_heard: list[int] = []


class StopSignal(KeyboardInterrupt):
    """A SIGTERM or SIGHUP, raised as Ctrl-C's ``KeyboardInterrupt`` is.

    Attributes:
        number: The signal's number.
    """

    def __init__(self, number: int):
        super().__init__(signal.Signals(number).name)
        self.number = number


def _raise(number: int, frame: FrameType | None) -> None:
    _heard.append(number)
    raise StopSignal(number)


@contextmanager
def stopping_on_signals() -> Iterator[None]:
    """SIGTERM and SIGHUP raise :class:`StopSignal` in the main thread while inside.

    Outside the main thread (where Python lets no handler be set) it does nothing.
    """
    _heard.clear()
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {number: signal.signal(number, _raise) for number in STOPPING}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def heard() -> int:
    """The first stopping signal received inside :func:`stopping_on_signals`, else SIGINT.

    A part that catches the ``KeyboardInterrupt`` itself (the plant server, the loop) reads here
    which signal stopped it.
    """
    return _heard[0] if _heard else int(signal.SIGINT)


def signal_name(number: int) -> str:
    """``"Ctrl-C"`` for SIGINT, else the signal's name (``"SIGTERM"``)."""
    return "Ctrl-C" if number == signal.SIGINT else signal.Signals(number).name


def exit_code(number: int) -> int:
    """The shell's code of a command ended by signal ``number``: 128 + ``number``."""
    return 128 + int(number)
