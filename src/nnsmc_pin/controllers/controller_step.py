"""The real-time controller step: one law stepped once per control period from a user's loop.

The specification of the kernel's ``nnsmc/controllers/controller_step.hpp`` (the compiled twin,
:class:`~nnsmc_pin.realtime.compiled_step.CompiledStep`), written to be read; a controller-level
concept, below the simulation, whose sampled loop
(:func:`~nnsmc_pin.simulation.python_engine.run_python`) steps its law through it, so that the
order of one period is written here alone:

1. the clock: the first step's ``t`` starts it; after it, ``t - t_good`` must be a whole number
   ``m >= 1`` of periods (within ``time_tolerance`` of a period, 0.25 by default), where
   ``t_good`` is the last good step's time. ``t`` is the period grid's time ``k dt`` (a frame's
   ``t``), not a jittery sensor stamp. ``m >= 2`` is :attr:`StepStatus.LATE`: ``m - 1`` missed
   periods are counted and one step is taken (one update, with the law's own ``dt``: never two at
   once). Off the grid, not after ``t_good``, or more than ``max_missed`` periods since it is
   :attr:`StepStatus.TIME_JUMP`, which latches until :meth:`ControllerStep.resume`. Faulted
   frames do not advance ``t_good``, so a burst of more than ``max_missed`` of them latches too:
   the law has then gone as long without a good step as after that many missed periods, and its
   state (the finite-difference history, the integral terms) is as stale;
2. the reference at ``t``;
3. the guards: ``q`` and ``v`` finite and within the guards' bounds, the reference finite;
4. the law's torque, and its guard (finite);
5. the limits (:meth:`~nnsmc_pin.plant.actuators.ActuatorLimits.apply`: the rate limit from the last
   command sent, then the torque limit), as the torque-source plant applies them;
6. in :meth:`ControllerStep.adapt`, the law's update with the law's own torque (as the simulator
   gives ``update`` the unclipped command).

A faulted step (a status >= ``NON_FINITE_STATE``) does not advance the clock, never touches the
adapted state (its ``adapt`` is a no-op) and sends the safe command: the nominal model's gravity
at the last good measured ``q`` through the torque limit (not the rate limit: a fault must not be
slowed), zero before any good step, or zero torque (:class:`SafeCommand`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import IntEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.step_guards import InputGuards
from nnsmc_pin.controllers.step_state import controller_state, restore_controller
from nnsmc_pin.exceptions import ConfigurationError, NnsmcError
from nnsmc_pin.plant.actuators import ActuatorLimits
from nnsmc_pin.trajectory import ReferenceSample

Vector = NDArray[np.float64]


class SafeCommand(IntEnum):
    """The torque a faulted step sends, named as the kernel's ``SafeCommand``."""

    GRAVITY_HOLD = 0  # the nominal G^(q) at the last good measured q, through the torque limit
    ZERO = 1


class StepStatus(IntEnum):
    """What one step did, the kernel's ``StepStatus``; from ``NON_FINITE_STATE`` on, a fault."""

    OK = 0
    LATE = 1  # on the period grid after m - 1 >= 1 missed periods: one step, one update
    NON_FINITE_STATE = 2  # q or v not finite (or of the wrong size)
    OUT_OF_RANGE = 3  # q outside [position_min, position_max] or |v| > velocity_limit
    NON_FINITE_REFERENCE = 4
    TIME_JUMP = 5  # off the grid, not after the last good step, or too many missed periods
    NON_FINITE_TORQUE = 6


def faulted(status: int) -> bool:
    """Whether ``status`` is a fault: the safe command was sent, the adapted state kept."""
    return status >= StepStatus.NON_FINITE_STATE


@dataclass(frozen=True)
class StepCounters:
    """The kernel record of a step's counts since construction (``controller_step_spec.hpp``).

    ``steps`` counts every command; each other field the commands that returned that status, and
    ``missed_periods`` the periods skipped in all gaps of the LATE steps.
    """

    steps: int = 0
    late: int = 0
    missed_periods: int = 0
    non_finite_state: int = 0
    out_of_range: int = 0
    non_finite_reference: int = 0
    time_jump: int = 0
    non_finite_torque: int = 0


_COUNTED = {
    StepStatus.NON_FINITE_STATE: "non_finite_state",
    StepStatus.OUT_OF_RANGE: "out_of_range",
    StepStatus.NON_FINITE_REFERENCE: "non_finite_reference",
    StepStatus.TIME_JUMP: "time_jump",
    StepStatus.NON_FINITE_TORQUE: "non_finite_torque",
}


def step_limits(limits: ActuatorLimits | None, nv: int) -> ActuatorLimits:
    """The torque and rate limits of a step of an ``nv``-joint law: ``limits``, or none.

    Raises:
        ConfigurationError: Limits of another size than the law's model.
    """
    limits = limits if limits is not None else ActuatorLimits.none(nv)
    if limits.torque.shape != (nv,):
        raise ConfigurationError(
            f"The step's torque limits have shape {limits.torque.shape}, the controller's model has "
            f"{nv} joints: give ActuatorLimits.of(controller.robot, ...)."
        )
    return limits


class ControllerStep:
    """The Python engine's controller step over a Python :class:`Controller` (it adapts it).

    Args:
        controller: The law; its nominal model (``controller.robot``) gives the safe command.
        reference: Callable ``t -> ReferenceSample`` (a scenario's reference).
        limits: Torque and rate limits applied in the step; none by default.
        guards: Input guards and the clock's bounds; finiteness only by default.
        adapt: Run the law's update in :meth:`adapt`.
        safe: The command a fault sends.
        dt: The control period [s]; the law's own ``dt`` by default, and refused if it differs
            from it (the law integrates with its own).

    Raises:
        ConfigurationError: Limits or guards of another size than the controller's model, or a
            ``dt`` other than the law's.
    """

    def __init__(
        self,
        controller: Controller,
        reference: Any,
        limits: ActuatorLimits | None = None,
        guards: InputGuards | None = None,
        adapt: bool = True,
        safe: SafeCommand = SafeCommand.GRAVITY_HOLD,
        dt: float | None = None,
    ):
        nv = controller.robot.nv
        self.controller = controller
        self.reference = reference
        self.dt = float(controller.dt)
        if dt is not None and not abs(float(dt) - self.dt) <= 1e-9 * self.dt:
            raise ConfigurationError(
                f"The step's period dt = {dt} s differs from the law's own dt = {self.dt} s: build "
                "the law with the step's period."
            )
        self.limits = step_limits(limits, nv)
        self.guards = (guards if guards is not None else InputGuards()).checked(nv)
        self._bounds: tuple[Vector | None, ...] = tuple(
            None if x is None else np.asarray(x, dtype=float)
            for x in (self.guards.position_min, self.guards.position_max, self.guards.velocity_limit)
        )
        self.adapt_enabled = bool(adapt)
        self.safe = SafeCommand(safe)
        self.nv = nv
        self._sent = np.zeros(nv)
        self._law = np.full(nv, np.nan)
        self._q_good: Vector | None = None
        self._t_good = 0.0
        self._started = False
        self._latched = False
        self._gap = 1
        self._pending: tuple[float, Vector, Vector, ReferenceSample, Vector] | None = None
        self._counts = {f.name: 0 for f in fields(StepCounters)}
        self.status = StepStatus.OK

    def step(self, t: float, q: Vector, v: Vector, out: Vector | None = None) -> StepStatus:
        """One period: :meth:`command` then :meth:`adapt`; the command [N m] goes into ``out``."""
        status = self.command(t, q, v, out)
        self.adapt()
        return status

    def command(self, t: float, q: Vector, v: Vector, out: Vector | None = None) -> StepStatus:
        """The first half: clock, reference, guards, law torque, limits (see the module)."""
        self._counts["steps"] += 1
        self._pending = None
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        if q.shape != (self.nv,) or v.shape != (self.nv,):  # a frame of the wrong size is no state
            self._law = np.full(self.nv, np.nan)
            return self._fault(StepStatus.NON_FINITE_STATE, out)
        if not self._clock(t):
            self._law = np.full(self.nv, np.nan)
            return self._fault(StepStatus.TIME_JUMP, out)
        ref = self.reference(t)
        status = self._guard(q, v, ref)
        # The law's torque on a faulted state too, as the kernel computes it (never sent).
        with np.errstate(all="ignore"):
            try:
                law = np.asarray(self.controller.torque(t, q, v, ref), dtype=float)
            except NnsmcError:  # a Python law that refuses a non-finite state
                law = np.full(self.nv, np.nan)
        self._law = law
        if status == StepStatus.OK and not np.isfinite(law).all():
            status = StepStatus.NON_FINITE_TORQUE
        if faulted(status):
            return self._fault(status, out)
        if self.limits.limited:
            self._sent = self.limits.apply(law, self._sent, self.dt)
        else:
            self._sent = law.copy()
        if self._gap >= 2:
            status = StepStatus.LATE
            self._counts["late"] += 1
            self._counts["missed_periods"] += self._gap - 1
        self._started = True
        self._t_good = t
        self._q_good = q.copy()
        self._gap = 1
        self._pending = (t, q.copy(), v.copy(), ref, law)
        return self._sent_as(status, out)

    def adapt(self) -> None:
        """The second half: the law's update of the last non-faulted command, once."""
        pending, self._pending = self._pending, None
        if pending is not None and self.adapt_enabled:
            t, q, v, ref, law = pending
            self.controller.update(t, q, v, ref, law)

    def resume(self, t: float) -> None:
        """Clear a latched TIME_JUMP: the next step at ``t`` [s] is taken as on time."""
        self._latched = False
        if self._started and np.isfinite(t):
            self._t_good = t - self.dt
        else:
            self._started = False

    @property
    def law_torque(self) -> Vector:
        """The law's torque of the last command before the limits [N m] (NaN after a TIME_JUMP)."""
        return self._law.copy()

    @property
    def command_sent(self) -> Vector:
        """The last command sent [N m]."""
        return self._sent.copy()

    @property
    def latched(self) -> bool:
        """Whether a TIME_JUMP holds until :meth:`resume`."""
        return self._latched

    @property
    def counters(self) -> StepCounters:
        """The counts since construction."""
        return StepCounters(**self._counts)

    def state(self) -> Any:
        """The adapted state as the kernel reports it (None for a law that does not adapt)."""
        return controller_state(self.controller)

    def restore(self, state: Any) -> None:
        """Take an adapted state (a warm start), refused if of another law or of wrong shapes.

        Raises:
            ConfigurationError: ``state`` is not this law's state record, a field's shape differs,
                or a value is outside the law's bounds (named with the bound).
        """
        restore_controller(self.controller, state)

    def _clock(self, t: float) -> bool:
        if self._latched:
            return False
        if not np.isfinite(t):
            self._latched = True
            return False
        if not self._started:
            self._gap = 1
            return True
        gap = (t - self._t_good) / self.dt
        m = float(np.rint(gap))
        tolerance, most = self.guards.time_tolerance, self.guards.max_missed
        if not abs(gap - m) <= tolerance or not m >= 1.0 or m - 1.0 > most:
            self._latched = True
            return False
        self._gap = int(m)
        return True

    def _guard(self, q: Vector, v: Vector, ref: ReferenceSample) -> StepStatus:
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            return StepStatus.NON_FINITE_STATE
        low, high, speed = self._bounds
        if low is not None and (q < low).any():
            return StepStatus.OUT_OF_RANGE
        if high is not None and (q > high).any():
            return StepStatus.OUT_OF_RANGE
        if speed is not None and (np.abs(v) > speed).any():
            return StepStatus.OUT_OF_RANGE
        if not all(np.isfinite(np.asarray(x, dtype=float)).all() for x in ref):
            return StepStatus.NON_FINITE_REFERENCE
        return StepStatus.OK

    def _fault(self, status: StepStatus, out: Vector | None) -> StepStatus:
        self._counts[_COUNTED[status]] += 1
        if self.safe == SafeCommand.GRAVITY_HOLD and self._q_good is not None:
            self._sent = self.limits.clip(self.controller.robot.gravity(self._q_good))
        else:
            self._sent = np.zeros(self.nv)
        return self._sent_as(status, out)

    def _sent_as(self, status: StepStatus, out: Vector | None) -> StepStatus:
        self.status = status
        if out is not None:
            out[...] = self._sent
        return status

    def __repr__(self) -> str:
        return (
            f"ControllerStep({type(self.controller).__name__}, dt={self.dt}, "
            f"limited={self.limits.limited}, {self.guards}, safe={self.safe.name})"
        )
