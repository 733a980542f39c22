"""The record of one sweep run, and how it is written to disk.

:mod:`.runner` produces records; :mod:`.table` and :mod:`.figures` read them without importing
the runner or the simulator.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field

from nnsmc_pin.sweep.sweep_run import SweepRun

STATUSES = ("ok", "diverged", "error")
"""Run outcomes: finished, :class:`SimulationDivergedError`, any other exception."""


@dataclass(frozen=True)
class RunRecord:
    """The outcome of one run.

    Attributes:
        run: What was run.
        status: One of :data:`STATUSES`.
        error: Exception type and message; empty when ``ok``.
        diverged_time: Simulated time of the first bad sample [s], for a diverged run.
        metrics: ``(joint, window, metric, value)`` rows, joint 1-based; empty unless ``ok``.
        wall_time: Seconds of computation (not part of the table, which must be reproducible).
        empty_windows: ``(window, reason)`` of each window too short for metrics
            (:func:`nnsmc_pin.windows.minimum_window_samples`), whose values are NaN.
        code: The code that computed it (``nnsmc_pin.version.code_fingerprint()``); empty in
            records written before it was recorded.
    """

    run: SweepRun
    status: str
    error: str = ""
    diverged_time: float | None = None
    metrics: tuple[tuple[int, str, str, float], ...] = field(default=())
    wall_time: float = 0.0
    empty_windows: tuple[tuple[str, str], ...] = field(default=())
    code: str = ""

    def to_json(self) -> str:
        """Serialize; floats round-trip exactly (``repr``), NaN as ``NaN``."""
        return json.dumps(
            {
                "run_id": self.run.run_id,
                "run": asdict(self.run),
                "status": self.status,
                "error": self.error,
                "diverged_time": self.diverged_time,
                "metrics": [list(row) for row in self.metrics],
                "wall_time": self.wall_time,
                "empty_windows": [list(pair) for pair in self.empty_windows],
                "code": self.code,
            },
            indent=1,
        )

    @classmethod
    def from_json(cls, text: str) -> RunRecord:
        """Inverse of :meth:`to_json`."""
        data = json.loads(text)
        return cls(
            run=SweepRun(**data["run"]),
            status=data["status"],
            error=data["error"],
            diverged_time=data["diverged_time"],
            metrics=tuple((int(j), str(w), str(m), float(v)) for j, w, m, v in data["metrics"]),
            wall_time=float(data["wall_time"]),
            # Records written before empty windows were reported have none.
            empty_windows=tuple((str(w), str(r)) for w, r in data.get("empty_windows", [])),
            code=str(data.get("code", "")),
        )
