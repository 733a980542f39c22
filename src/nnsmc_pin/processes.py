"""Child processes that do not outlive their parent (Linux), for the sweep's workers and meshcat."""

from __future__ import annotations

import signal
import sys


def die_with_parent(signal_number: int = signal.SIGKILL) -> None:
    """In a child process: be sent ``signal_number`` when the parent exits, even by ``kill -9``.

    Linux's ``prctl(PR_SET_PDEATHSIG)``; elsewhere (or without libc) nothing happens.
    """
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal_number)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
