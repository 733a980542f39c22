"""The real-time requests a loop makes of the operating system, and its answers.

Twin of ``src/cpp/nnsmc/realtime/realtime_session_spec.hpp``: the kernel's loop runner and the plant
server's real-time mode each make these requests for their thread while they run and undo them at
the end (``realtime_session.hpp``). Each answer is a line: ``granted: ...`` or ``not granted: ...``
with the reason and what grants it (``CAP_SYS_NICE`` or ``ulimit -r`` for SCHED_FIFO,
``CAP_IPC_LOCK`` or ``ulimit -l`` for mlockall). A request that is not granted does not stop the
loop: it runs on the default scheduler, and its report says so.
"""

from __future__ import annotations

from dataclasses import dataclass

from nnsmc_pin.exceptions import ConfigurationError


@dataclass(frozen=True)
class RealtimeRequest:
    """What a loop asks for its thread.

    Attributes:
        priority: SCHED_FIFO priority, 1-99 (0: do not ask, the default scheduler).
        lock_memory: Ask for mlockall of the current and future pages.
        cpu: Pin the thread to this CPU (-1: do not pin).
    """

    priority: int = 80
    lock_memory: bool = True
    cpu: int = -1

    def __post_init__(self) -> None:
        if (
            not isinstance(self.priority, int)
            or isinstance(self.priority, bool)
            or not 0 <= self.priority <= 99
        ):
            raise ConfigurationError(
                f"priority = {self.priority!r} must be an integer in 0..99 (0: do not ask)."
            )
        if not isinstance(self.cpu, int) or isinstance(self.cpu, bool) or self.cpu < -1:
            raise ConfigurationError(f"cpu = {self.cpu!r} must be a CPU number >= 0, or -1 not to pin.")


QUIET = RealtimeRequest(priority=0, lock_memory=False)
"""No request: the default scheduler, pages unlocked, any CPU (tests, a shared machine)."""


@dataclass(frozen=True)
class RealtimeGrants:
    """What the operating system granted of the requests, or why not, one line each."""

    scheduler: str = ""
    memory: str = ""
    affinity: str = ""
