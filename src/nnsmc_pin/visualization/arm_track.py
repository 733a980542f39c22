"""One arm's motion to animate (:class:`ArmTrack`), and the colors of the arms by controller."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.simulation.result import SimulationResult

Color = tuple[float, float, float, float]

CONTROLLER_COLORS: dict[str, Color] = {
    "pd": (0.17, 0.63, 0.17, 1.0),
    "pdg": (0.58, 0.40, 0.74, 1.0),
    "smc": (1.0, 0.5, 0.05, 1.0),
    "nnsmc": (0.84, 0.15, 0.16, 1.0),
}
"""Arm color of each controller in side-by-side animations (RGBA in [0, 1])."""

REFERENCE_COLOR: Color = (0.6, 0.6, 0.6, 0.35)
PAYLOAD_COLOR: Color = (0.95, 0.75, 0.1, 1.0)


@dataclass(frozen=True)
class ArmTrack:
    """One arm's motion to show.

    Attributes:
        name: Name of the arm in the scene, e.g. the controller name.
        t: Sample times [s]. Shape (T,).
        q: Joint configurations [rad]. Shape (T, nq).
        color: RGBA color of the whole arm, or None for the URDF's own colors.
        payload_mass: Payload mass [kg] at each sample, or None for no payload. Shape (T,).
    """

    name: str
    t: NDArray[np.float64]
    q: NDArray[np.float64]
    color: Color | None = None
    payload_mass: NDArray[np.float64] | None = None

    @classmethod
    def from_result(cls, result: SimulationResult, color: Color | None = None) -> ArmTrack:
        """The actual motion of a run, in the controller's color by default."""
        color = color or CONTROLLER_COLORS.get(result.controller)
        return cls(result.controller, result.t, result.q, color, result.payload_mass)

    @classmethod
    def reference_of(cls, result: SimulationResult) -> ArmTrack:
        """The reference motion of a run, as a translucent ghost."""
        return cls("reference", result.t, result.q_ref, REFERENCE_COLOR)

    def sampled(self, times: NDArray[np.float64]) -> NDArray[np.float64]:
        """Configurations linearly interpolated at ``times`` [s]. Shape (len(times), nq)."""
        return np.column_stack([np.interp(times, self.t, joint) for joint in self.q.T])

    def payload_at(self, times: NDArray[np.float64]) -> NDArray[np.float64]:
        """Payload mass at ``times`` (zero-order hold) [kg]. Shape (len(times),)."""
        if self.payload_mass is None:
            return np.zeros(len(times))
        index = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, len(self.t) - 1)
        return self.payload_mass[index]
