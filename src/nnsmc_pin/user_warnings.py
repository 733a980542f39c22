"""Warnings that point at the user's line, not at the library's frame that raised them."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path
from types import FrameType

_PACKAGE = str(Path(__file__).resolve().parent)


def warn_user(message: str, category: type[Warning] = RuntimeWarning) -> None:
    """Warn at the first frame outside ``nnsmc_pin``: the user's call, whatever the depth below it.

    As ``warnings.warn(..., skip_file_prefixes=...)`` of Python 3.12, on Python 3.11.
    """
    frame: FrameType | None = sys._getframe(1)  # warn_user's caller: stacklevel 2 of warnings.warn
    level = 2
    while frame is not None and str(Path(frame.f_code.co_filename).resolve()).startswith(_PACKAGE):
        frame = frame.f_back
        level += 1
    warnings.warn(message, category, stacklevel=level)
