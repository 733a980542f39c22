"""The compiled controller step (the kernel's ``ControllerStep``) and the records it is built from.

What of the step needs the kernel: the Python twin, the specification, is
:mod:`nnsmc_pin.controllers.controller_step`. :func:`step_spec` gathers a controller's kernel
record, a reference, the limits and the guards into a :class:`ControllerStepSpec` (here, not
beside the twin, because its ``controller`` is the simulation's :class:`ControllerSpec` record and
its ``dynamics`` the simulation's :class:`RigidBodyTerms`); :func:`scenario_step_spec`
does it from a scenario name and a controller name, as ``nnsmc-pin simulate`` builds them.
:class:`CompiledStep` runs it: ``step(t, q, v, out)`` releases the GIL, reads ``q`` and ``v``
without a copy, writes the command into ``out`` (a float64 array of nv) and returns the
:class:`~nnsmc_pin.controllers.controller_step.StepStatus` value as an int.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.boundary import from_kernel, kernel_spec_of, to_kernel
from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.controller_step import SafeCommand, StepCounters, step_limits
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.controllers.step_guards import InputGuards
from nnsmc_pin.controllers.step_state import state_record
from nnsmc_pin.exceptions import ConfigurationError, GeneratedDynamicsError
from nnsmc_pin.model.robot import RobotModel, load_robot
from nnsmc_pin.plant.actuators import ActuatorLimits, ActuatorSpec
from nnsmc_pin.scenario.gain_tables import constructor_options
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.compiled_kernel import _core
from nnsmc_pin.simulation.generated_dynamics import DYNAMICS, RigidBodyTerms
from nnsmc_pin.simulation.kernel_models import ModelParser, native_model
from nnsmc_pin.simulation.run_record import ControllerSpec

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class ControllerStepSpec:
    """The kernel record of a controller step (``controller_step_spec.hpp``), field by field.

    Built by :func:`step_spec`, which checks it. ``limits`` are applied in the step; the guards
    (None: finiteness only) bound ``q`` [rad] and ``|v|`` [rad/s]; ``max_missed`` and
    ``time_tolerance`` (a fraction of a period) bound the clock; ``dynamics`` is the nominal
    model's rigid-body terms.
    """

    controller: ControllerSpec
    reference: Any
    dt: float
    limits: ActuatorSpec
    position_min: Vector | None
    position_max: Vector | None
    velocity_limit: Vector | None
    max_missed: int
    time_tolerance: float
    adapt: bool
    safe: SafeCommand
    dynamics: RigidBodyTerms


def step_spec(
    controller: Controller,
    reference: Any,
    limits: ActuatorLimits | None = None,
    guards: InputGuards | None = None,
    *,
    adapt: bool = True,
    safe: SafeCommand = SafeCommand.GRAVITY_HOLD,
    dynamics: str | None = None,
) -> ControllerStepSpec:
    """The record of a step of ``controller`` (its current state: a warm start) on ``reference``.

    Args:
        controller: A built-in law; its ``dt`` is the step's period.
        reference: A built-in reference (a scenario's ``reference``).
        limits: Torque and rate limits applied in the step; none by default.
        guards: Input guards; finiteness only by default.
        adapt: Run the law's update.
        safe: The command a fault sends.
        dynamics: ``"generated"``, ``"pinocchio"``, or None: generated where it builds.

    Raises:
        ConfigurationError: A part without a kernel twin (named), limits or guards of another
            size, or an unknown ``dynamics``.
        GeneratedDynamicsError: ``dynamics="generated"`` and the library does not build.
    """
    nv = controller.robot.nv
    limits = step_limits(limits, nv)
    guards = (guards if guards is not None else InputGuards()).checked(nv)
    law = kernel_spec_of(controller, "controller", builtin="a built-in controller")
    return ControllerStepSpec(
        controller=ControllerSpec(nominal=controller.robot, law=law),
        reference=kernel_spec_of(reference, "reference", builtin="built in"),
        dt=float(controller.dt),
        limits=limits.kernel_spec(),
        position_min=guards.position_min,  # type: ignore[arg-type]
        position_max=guards.position_max,  # type: ignore[arg-type]
        velocity_limit=guards.velocity_limit,  # type: ignore[arg-type]
        max_missed=int(guards.max_missed),
        time_tolerance=float(guards.time_tolerance),
        adapt=bool(adapt),
        safe=SafeCommand(safe),
        dynamics=RigidBodyTerms(_dynamics(controller.robot, dynamics)),
    )


@dataclass(frozen=True)
class ScenarioStep:
    """A scenario's controller, reference and actuator limits, as ``simulate`` builds them.

    ``controller`` is built on the scenario's nominal model with its ``[controllers.NAME]`` gains;
    ``limits`` are the scenario's drives (the URDF's effort limits, ``torque_limit``,
    ``rate_limit``).
    """

    scenario: Scenario
    controller: Controller
    reference: Any
    limits: ActuatorLimits


def scenario_step(
    scenario: str | Scenario, controller: str, robot: RobotModel | None = None
) -> ScenarioStep:
    """The parts of a step of registered ``controller`` on ``scenario`` (a name or a loaded one).

    Raises:
        ConfigurationError: An unknown controller or scenario (as ``nnsmc-pin simulate``).
    """
    loaded = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    robot = robot or load_robot(loaded.robot)  # the true robot, whose drives limit the torque
    gains = constructor_options(loaded.controllers.get(controller, {}))
    law = make_controller(controller, loaded.nominal_robot(robot), loaded.dt, **gains)
    limits = ActuatorLimits.of(robot, loaded.torque_limit, loaded.rate_limit)
    return ScenarioStep(loaded, law, loaded.reference, limits)


def scenario_step_spec(
    scenario: str | Scenario,
    controller: str,
    guards: InputGuards | None = None,
    *,
    limits: bool = True,
    adapt: bool = True,
    safe: SafeCommand = SafeCommand.GRAVITY_HOLD,
    dynamics: str | None = None,
) -> ControllerStepSpec:
    """:func:`step_spec` of :func:`scenario_step`; ``limits=False`` leaves the torque unlimited."""
    parts = scenario_step(scenario, controller)
    return step_spec(
        parts.controller,
        parts.reference,
        parts.limits if limits else None,
        guards,
        adapt=adapt,
        safe=safe,
        dynamics=dynamics if dynamics is not None else parts.scenario.dynamics,
    )


class CompiledStep:
    """The kernel's controller step, built from its record: the hot path of a loop.

    ``step``, ``command`` and ``adapt`` are the compiled methods themselves (no Python frame
    between the caller and C++): ``step(t, q, v, out) -> int`` (a StepStatus value) with ``q``,
    ``v`` float64 arrays of nv and ``out`` a writable contiguous float64 array of nv, which
    receives the command [N m].

    Raises:
        ConfigurationError: The kernel refuses the record (its message names the field) or a part
            has no kernel twin.
    """

    def __init__(self, spec: ControllerStepSpec):
        self.spec = spec
        try:
            native = to_kernel(spec, _core, ModelParser(spec.dynamics.value))
            self._native = _core.ControllerStep(native)
        except ValueError as e:  # KernelUnsupported is a ConfigurationError, a ValueError
            raise ConfigurationError(
                f"The compiled step refused its record: {e}. Fix that field."
            ) from e
        self.step = self._native.step
        self.command = self._native.command
        self.adapt = self._native.adapt
        self.resume = self._native.resume
        self.nv = int(self._native.nv)

    @property
    def native(self) -> Any:
        """The kernel's ``ControllerStep`` object itself (``nnsmc_pin._core.ControllerStep``)."""
        return self._native

    @property
    def law_torque(self) -> np.ndarray:
        """The law's torque of the last command, before the limits [N m]."""
        return np.array(self._native.law_torque)

    @property
    def command_sent(self) -> np.ndarray:
        """The last command sent [N m]."""
        return np.array(self._native.command_sent)

    @property
    def latched(self) -> bool:
        """Whether a TIME_JUMP holds until ``resume(t)``."""
        return bool(self._native.latched)

    @property
    def counters(self) -> StepCounters:
        """The counts since construction."""
        return from_kernel(self._native.counters, StepCounters)

    def gains(self) -> np.ndarray:
        """The adapted gains as one row of the simulator's log."""
        return np.array(self._native.gains())

    def state(self) -> Any:
        """The adapted state as the law's state record (None for a law that does not adapt)."""
        native = self._native.state()
        return None if native is None else from_kernel(native, _STATE_RECORDS[type(native).__name__])

    def restore(self, state: Any) -> None:
        """Take an adapted state (a warm start).

        Raises:
            ConfigurationError: Another law's state, wrong sizes or a value outside the law's
                bounds, as the kernel refuses it (the field, the value and the bound are named).
        """
        try:
            self._native.restore(None if state is None else to_kernel(state, _core))
        except (TypeError, ValueError) as e:
            raise ConfigurationError(f"The compiled step refused the state: {e}.") from e

    def __repr__(self) -> str:
        return (
            f"CompiledStep({type(self.spec.controller.law).__name__}, dt={self.spec.dt}, nv={self.nv})"
        )


def _dynamics(robot: RobotModel, dynamics: str | None) -> str:
    """The nominal model's terms: as asked, or generated where the library builds."""
    if dynamics is not None:
        if dynamics not in DYNAMICS:
            raise ConfigurationError(
                f"dynamics must be one of {list(DYNAMICS)} (or None: generated where it builds), got "
                f"{dynamics!r}."
            )
        return dynamics
    try:
        native_model(robot, "generated")
    except GeneratedDynamicsError:
        return "pinocchio"
    return "generated"


def _state_records() -> dict[str, type]:
    """Every adapting law's state record by name, from the controller classes' restore_state."""
    records: dict[str, type] = {}
    pending = list(Controller.__subclasses__())
    while pending:
        kind = pending.pop()
        pending.extend(kind.__subclasses__())
        record = state_record(kind)
        if record is not None:
            records[record.__name__] = record
    return records


_STATE_RECORDS = _state_records()
