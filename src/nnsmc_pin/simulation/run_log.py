"""What an engine logs during a run, the divergence found in it, and the result assembled from it.

Both engines write a :class:`RunLog` (the Python loop sample by sample, the kernel into its
preallocated arrays); :meth:`RunLog.divergence` words the first sample outside the
:class:`~.resolved_run.DivergenceLimits` the same way for both, and :func:`assemble_result` makes
the :class:`~.result.SimulationResult`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import SimulationDivergedError
from nnsmc_pin.plant.plant import Plant
from nnsmc_pin.simulation.resolved_run import DivergenceLimits, SimulationSpec
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.trajectory import reference_table

Vector = NDArray[np.float64]


DIVERGENCE_HINT = (
    "A sampled loop with a large gain on a small inertia is unstable when gain * dt / M_ii > 2: "
    "reduce dt, use mode='continuous' (the control law inside the integrator), or lower the gains."
)
"""How to fix a loop whose state or torque left its bounds; ends the divergence message."""


def assemble_result(spec: SimulationSpec, log: RunLog) -> SimulationResult:
    """The :class:`SimulationResult` of a finished run from its log, for either engine."""
    timing = spec.timing
    ref_rows = np.arange(spec.rows) * timing.every
    q_ref, v_ref, _ = reference_table(spec.reference, ref_rows * timing.dt)
    first_steps, masses = spec.plant.payload.changes(timing.dt, timing.steps)
    levels = np.searchsorted(first_steps, ref_rows, side="right") - 1
    controller = spec.controller
    return SimulationResult(
        t=cast("NDArray[np.float64]", ref_rows * timing.dt),
        q=log.q,
        v=log.v,
        q_ref=q_ref,
        v_ref=v_ref,
        tau=log.tau,
        tau_cmd=log.tau_cmd,
        torque_limit=spec.plant.actuators.torque,
        payload_mass=masses[levels],
        gains=log.gains,
        controller=getattr(controller, "name", type(controller).__name__),
        scenario=spec.scenario,
        dt=timing.dt,
        mode=timing.mode,
        log_period=timing.every * timing.dt,
        q_measured=log.q_read,
        v_measured=log.v_read,
        signals=log.signals,
        metadata={
            **spec.metadata,
            "initial_gains": {
                name: np.asarray(value).tolist() for name, value in log.initial_gains.items()
            },
        },
    )


@dataclass
class RunLog:
    """The logged histories of a run, one row per logged sample; either engine fills one.

    Attributes:
        q: True joint positions [rad]. Shape (rows, nv).
        v: True joint velocities [rad/s]. Shape (rows, nv).
        tau: Applied torques [N m], the commands after the actuator limits. Shape (rows, nv).
        tau_cmd: Commanded torques [N m], the controller's output. Shape (rows, nv).
        q_read: Positions the controller read [rad], with a measurement model. Shape (rows, nv).
        v_read: Velocities the controller read [rad/s], likewise.
        gains: Adapted weights by name, each shape (rows, ...).
        checked: Rows already checked for divergence.
        initial_gains: The adapted weights before the first sample.
        signals: Extra signals of the plant by name (the hydraulic plant's pressures, spools),
            each shape (rows, ...).
    """

    q: Vector
    v: Vector
    tau: Vector
    tau_cmd: Vector
    q_read: Vector | None
    v_read: Vector | None
    gains: dict[str, Vector]
    checked: int = 0
    initial_gains: dict[str, Vector] = field(default_factory=dict)
    signals: dict[str, Vector] = field(default_factory=dict)

    @classmethod
    def empty(cls, rows: int, nv: int, measured: bool) -> RunLog:
        """Preallocated histories of ``rows`` samples."""
        return cls(
            np.empty((rows, nv)),
            np.empty((rows, nv)),
            np.empty((rows, nv)),
            np.empty((rows, nv)),
            np.empty((rows, nv)) if measured else None,
            np.empty((rows, nv)) if measured else None,
            {},
        )

    def record(
        self,
        row: int,
        q: Vector,
        v: Vector,
        tau: Vector,
        tau_cmd: Vector,
        gains: dict[str, Vector],
        q_read: Vector,
        v_read: Vector,
    ) -> None:
        """Write one logged sample; ``gains`` are the weights that produced ``tau_cmd``."""
        self.q[row] = q
        self.v[row] = v
        self.tau[row] = tau
        self.tau_cmd[row] = tau_cmd
        if self.q_read is not None and self.v_read is not None:
            self.q_read[row] = q_read
            self.v_read[row] = v_read
        for name, value in gains.items():
            history = self.gains.get(name)
            if history is None:
                history = self.gains[name] = np.full((self.q.shape[0],) + np.shape(value), np.nan)
            history[row] = value

    def record_signals(self, row: int, signals: dict[str, Vector]) -> None:
        """Write one logged sample of the plant's extra signals."""
        for name, value in signals.items():
            history = self.signals.get(name)
            if history is None:
                history = self.signals[name] = np.full((self.q.shape[0],) + np.shape(value), np.nan)
            history[row] = value

    def divergence(
        self, lo: int, hi: int, limits: DivergenceLimits, plant: Plant, period: float
    ) -> SimulationDivergedError | None:
        """The error of the first sample in rows ``lo .. hi - 1`` that is out of bounds, or None.

        Non-finite values are out of bounds. The one divergence check of both engines: the kernel
        stops at the first such row and reports it through this method.
        """
        blocks = (
            ("q", self.q, limits.position, "rad"),
            ("qdot", self.v, limits.velocity, "rad/s"),
            ("tau", self.tau_cmd, limits.torque, "N m"),
        )
        bad = np.zeros(hi - lo, dtype=bool)
        for _, values, bound, _ in blocks:
            bad |= ~np.all(np.abs(values[lo:hi]) <= bound, axis=1)  # NaN fails the comparison
        if not bad.any():
            return None
        first = lo + int(np.argmax(bad))
        for label, values, bound, unit in blocks:
            joints = np.flatnonzero(~(np.abs(values[first]) <= bound))
            if joints.size:
                joint = int(joints[0])
                name = plant.robot.joint_names[joint]
                t = first * period
                return SimulationDivergedError(
                    f"Simulation diverged at t = {t:.6g} s in joint {joint + 1} ({name}): "
                    f"{label} = {values[first, joint]:.6g} {unit} exceeds the bound {bound:g} "
                    f"{unit} (or is not finite). State at that sample: q = {self.q[first]}, "
                    f"qdot = {self.v[first]}, tau = {self.tau_cmd[first]}. {DIVERGENCE_HINT}",
                    time=t,
                    joint=joint,
                    signal=label,
                )
        raise AssertionError("unreachable: a bad row has a bad joint")
