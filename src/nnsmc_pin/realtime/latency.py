"""The latency distribution a real-time loop reports (twin of ``nnsmc/realtime/latency_spec.hpp``).

The kernel fills it from a histogram of 20 ns bins up to 1 ms (``latency.hpp``): a quantile is the
upper edge of its bin; one beyond 1 ms is reported as the maximum, which is exact.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class LatencySummary:
    """Quantiles of one timing of a loop [s].

    Attributes:
        count: Samples.
        p50, p99, p999: The median, the 99th and the 99.9th percentile [s].
        max: The largest sample [s].
        mean: The mean [s].
        over_1ms: Samples beyond 1 ms.
    """

    count: int = 0
    p50: float = 0.0
    p99: float = 0.0
    p999: float = 0.0
    max: float = 0.0
    mean: float = 0.0
    over_1ms: int = 0

    def line(self, name: str) -> str:
        """One line in microseconds: ``name: p50 0.6 us, p99 0.9 us, p99.9 1.2 us, max 14.0 us (n)``."""
        if not self.count:
            return f"{name}: no samples"
        us = [f"{1e6 * x:.1f}" for x in (self.p50, self.p99, self.p999, self.max)]
        quantiles = f"p50 {us[0]} us, p99 {us[1]} us, p99.9 {us[2]} us, max {us[3]} us"
        return f"{name}: {quantiles} ({self.count} samples)"
