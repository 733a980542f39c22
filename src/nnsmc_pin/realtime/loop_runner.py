"""The loop runner: a compiled controller step driven at a fixed period by a plant over a link.

The loop itself is the kernel's (``src/cpp/nnsmc/realtime/loop_runner.hpp``): a Python loop cannot
hold a 1 kHz period (its p99.9 is 8-12 ms on this machine, the garbage collector's pauses). This
module is its records and its call: :func:`run_loop` opens the controller's end of a link, runs the
loop in a kernel thread with the GIL released, reports its progress and turns Ctrl-C (or a SIGTERM the
caller maps to KeyboardInterrupt) into a clean stop: the loop sends STOP, drains its log and returns.

The watchdog (:class:`LoopSpec`): the loop latches the safe state after ``missed_frames``
consecutive periods without a new sensor frame, ``faults_to_safe`` consecutive faulted steps (a
NaN frame is one) or a gap of more than ``max_sequence_gap`` frames; from then on it sends the SAFE
command (the step's safe torque, flagged) for ``safe_periods`` periods, then STOP.
"""

from __future__ import annotations

import enum
import threading
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

from nnsmc_pin.boundary import from_kernel, to_kernel
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.realtime.latency import LatencySummary
from nnsmc_pin.realtime.plant_link import controller_link
from nnsmc_pin.realtime.realtime_session import RealtimeGrants, RealtimeRequest
from nnsmc_pin.simulation.compiled_kernel import _core


class LoopEnd(enum.IntEnum):
    """Why a loop ended (the kernel's ``LoopEnd``). The ``SAFE_`` ends latched the safe state."""

    PERIODS = 0
    PLANT_ENDED = 1
    STOPPED = 2
    NO_FIRST_FRAME = 3
    SAFE_MISSED_FRAMES = 4
    SAFE_FAULT = 5
    SAFE_SEQUENCE_GAP = 6
    SAFE_PLANT = 7

    @property
    def safe(self) -> bool:
        """Whether the loop ended in the safe state."""
        return self.name.startswith("SAFE_")


@dataclass(frozen=True)
class LoopSpec:
    """How the loop runs (the kernel's ``LoopSpec``; see ``loop_runner_spec.hpp`` for each field).

    Attributes:
        period: The control period [s]; the step's ``dt``.
        periods: Periods to run; 0 until the plant ends or the loop is stopped.
        lockstep: Wait for each frame, no clock: a deterministic run.
        frame_timeout: Lockstep: the wait after which a period has missed its frame [s].
        first_frame_timeout: The wait for the plant's first frame [s].
        missed_frames, faults_to_safe, max_sequence_gap: The watchdog's limits.
        safe_periods: SAFE commands sent after latching, before STOP.
        realtime: The real-time requests for the loop's thread (:data:`~.realtime_session.QUIET`: none).
        log: The loop's log file ("": none), read by :func:`~.loop_log.read_loop_log`.
        log_capacity: Rows in the log's ring.
    """

    period: float = 1e-3
    periods: int = 0
    lockstep: bool = False
    frame_timeout: float = 1.0
    first_frame_timeout: float = 10.0
    missed_frames: int = 20
    faults_to_safe: int = 1
    max_sequence_gap: int = 20
    safe_periods: int = 20
    realtime: RealtimeRequest = RealtimeRequest()
    log: str = ""
    log_capacity: int = 1 << 14

    def __post_init__(self) -> None:
        for name in ("period", "frame_timeout", "first_frame_timeout"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 < value < float("inf")):
                raise ConfigurationError(
                    f"LoopSpec.{name} must be a finite time > 0 [s], got {value!r}."
                )
        least = {"periods": 0, "missed_frames": 1, "faults_to_safe": 1, "max_sequence_gap": 0}
        least.update({"safe_periods": 1, "log_capacity": 1})
        for name, bound in least.items():
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < bound:
                raise ConfigurationError(
                    f"LoopSpec.{name} must be an integer >= {bound}, got {value!r}."
                )


@dataclass(frozen=True)
class LoopLogStats:
    """The log's rows: published, dropped (the ring was full), appended to the file, write errors."""

    written: int = 0
    dropped: int = 0
    drained: int = 0
    write_errors: int = 0


@dataclass(frozen=True)
class LoopReport:
    """What a loop did (the kernel's ``LoopReport``; each count is described there).

    ``step`` is the controller step's counters and ``link`` the link's, as dicts by name.
    """

    end: LoopEnd
    periods: int
    frames: int
    late_frames: int
    lost_frames: int
    sequence_gaps: int
    nan_frames: int
    faulted_steps: int
    deadline_misses: int
    safe_commands: int
    first_safe_period: int
    fault_period: int
    wake: LatencySummary
    compute: LatencySummary
    cycle: LatencySummary
    step: dict[str, int]
    link: dict[str, int]
    log: LoopLogStats
    realtime: RealtimeGrants

    @classmethod
    def from_kernel(cls, native: Any) -> LoopReport:
        """The report of the kernel's struct."""
        nested: dict[str, type] = {
            "wake": LatencySummary,
            "compute": LatencySummary,
            "cycle": LatencySummary,
            "realtime": RealtimeGrants,
            "log": LoopLogStats,
        }
        values: dict[str, Any] = {}
        for f in fields(cls):
            value = getattr(native, f.name)
            if f.name in nested:
                value = from_kernel(value, nested[f.name])
            elif f.name in ("step", "link"):
                value = {name: int(getattr(value, name)) for name in type(value).fields}
            elif f.name == "end":
                value = LoopEnd(int(value))
            else:
                value = int(value)
            values[f.name] = value
        return cls(**values)

    def lines(self) -> list[str]:
        """The report in a few lines, as ``nnsmc-pin run-loop`` prints it."""
        out = [
            f"ended: {self.end.name.lower()} after {self.periods} periods ({self.frames} frames)",
            f"frames: {self.late_frames} late, {self.lost_frames} lost in {self.sequence_gaps} gaps, "
            f"{self.nan_frames} not finite; {self.faulted_steps} faulted steps; "
            f"{self.deadline_misses} deadline misses; {self.safe_commands} safe commands",
            self.wake.line("wake-up latency"),
            self.compute.line("step compute"),
            self.cycle.line("frame to command"),
            f"real time: scheduler {self.realtime.scheduler}; memory {self.realtime.memory}; "
            f"affinity {self.realtime.affinity}",
        ]
        if self.log.written:
            out.append(
                f"log: {self.log.drained} of {self.log.written} rows written, {self.log.dropped} dropped"
            )
        return out


POLL_PERIOD = 0.05
"""Seconds between two looks of :func:`run_loop` at a running loop (progress, Ctrl-C)."""


def run_loop(
    step: Any,
    link: Any,
    spec: LoopSpec,
    progress: Callable[[int], None] | None = None,
) -> LoopReport:
    """Run ``step`` (a compiled controller step) against the plant at ``link`` until the loop ends.

    Args:
        step: The compiled step (:class:`~nnsmc_pin.realtime.CompiledStep`); the loop holds it
            while it runs, so its state after the run is the loop's.
        link: The controller's end of a link (:func:`~.plant_link.controller_link`, or an
            :class:`~.plant_link.InProcessLink`'s ``controller``), or the plant's address: ``shm:NAME``,
            ``udp:PORT`` or ``udp:PLANT_PORT:CONTROLLER_PORT``.
        spec: The loop.
        progress: Called with the periods done, every :data:`POLL_PERIOD` s.

    A KeyboardInterrupt (Ctrl-C, or a SIGTERM the caller turns into one) stops the loop cleanly: it
    sends STOP and drains its log, and the report (``end`` STOPPED) is returned.

    Raises:
        ConfigurationError: The kernel refused the loop (its message says which value).
        LinkError: The link cannot be opened (no plant at that address).
    """
    if isinstance(link, str):
        link = controller_link(link)
    try:
        runner = _core.LoopRunner(to_kernel(spec, _core), step.native, link.end)
    except ValueError as e:
        raise ConfigurationError(f"The loop runner refused its specification: {e}.") from e
    control = _core.LoopControl()
    box: dict[str, Any] = {}
    finished = threading.Event()

    def work() -> None:
        try:
            box["report"] = runner.run(control)
        except BaseException as e:  # noqa: BLE001 - re-raised in the calling thread
            box["error"] = e
        finally:
            finished.set()

    threading.Thread(target=work, name="nnsmc-loop", daemon=True).start()
    while True:
        try:
            while not finished.wait(POLL_PERIOD):
                if progress is not None:
                    progress(control.periods)
            break
        except KeyboardInterrupt:  # stop the loop, then wait for its end
            control.stop()
    if "error" in box:
        raise box["error"]
    return LoopReport.from_kernel(box["report"])
