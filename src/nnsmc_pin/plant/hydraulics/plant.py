"""The hydraulic plant: the rigid arm of :class:`~nnsmc_pin.plant.plant.Plant` driven by valves.

The plant holds the bench's parts and its state, shape (6 n + 1,) for n joints::

    x = (q [rad], v [rad/s], c_a [m^3], c_b [m^3], x_v [-], x_v' [1/s], p_s [Pa])

the joints, the chambers' oil (:mod:`.chamber`), the spools and the supply
(:mod:`.supply`). Its concepts are modules that take its parts (:class:`~.parts.BenchParts`),
so none imports it:

:mod:`.parts` (the state's geometry), :mod:`.assembly` (the parts built), :mod:`.rates` (the
right-hand side and the ledger), :mod:`.stepping` (a period's integration), :mod:`.sampled_loop`
(the digital torque loop), :mod:`.linear_analysis` (frequencies, probe, linearization),
:mod:`.signals` (the log) and :mod:`.bench_spec` (the kernel records).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from nnsmc_pin.exceptions import StepTooStiffError
from nnsmc_pin.model.cylinder import HydraulicCylinder
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.plant.actuators import ActuatorLimits
from nnsmc_pin.plant.friction import JointFriction
from nnsmc_pin.plant.hydraulics import assembly, linear_analysis, rates, signals, stepping, supply
from nnsmc_pin.plant.hydraulics.bench_spec import (
    HydraulicSpec,
    HydraulicState,
    kernel_bench,
    starting_state,
)
from nnsmc_pin.plant.hydraulics.capacity import TorqueCapacity
from nnsmc_pin.plant.hydraulics.chamber import Oil
from nnsmc_pin.plant.hydraulics.parameters import HydraulicParameters
from nnsmc_pin.plant.hydraulics.parts import (
    kinematics,
    pressures_in,
    split,
    start_state,
    volumes,
    with_pressures,
)
from nnsmc_pin.plant.hydraulics.port_valves import port_valve_spec
from nnsmc_pin.plant.hydraulics.rates import HydraulicTerms
from nnsmc_pin.plant.hydraulics.sampled_loop import sample_loop
from nnsmc_pin.plant.hydraulics.servo_valve import ServoValve
from nnsmc_pin.plant.hydraulics.signals import SIGNALS, SimulationLog
from nnsmc_pin.plant.kink_location import KINK_WINDOW
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.plant.plant import Plant, PlantSpec

__all__ = [
    "SIGNALS",
    "HydraulicPlant",
    "HydraulicSpec",
    "HydraulicState",
]

Vector = NDArray[np.float64]


class HydraulicPlant(Plant):
    """The arm of :class:`Plant` (payload, friction) driven by valve-controlled actuators.

    :meth:`hold` takes the controller's torque command as the inner loops' reference, and
    :meth:`advance` integrates one control period under it, with the hydraulic state kept in
    :attr:`state` and the oil and energy each element passed in :attr:`ledger`. The torque-source
    limits of :class:`Plant` do not apply; the valves' saturation limits the torque instead.

    Attributes:
        parameters: The hydraulic parameters.
        drives: One actuator per joint.
        arrays: The actuators' constants as arrays over the joints.
        valve: The valves.
        inner_loop: The torque-to-valve loop.
        seal_friction: The seals' friction coefficients over the joints.
        oil: The equation of state of the chambers' oil (:mod:`.chamber`).
        ports: The chambers' relief and check valves (:mod:`.port_valves`).
        supply: The supply's kernel record (:mod:`.supply`).
        state: The full state vector, see the module docstring. Shape (6 n + 1,).
        ledger: The cumulative oil [m^3] and energy [J] of every element since :meth:`reset`
            (:mod:`.balances`). Shape (13 n + 4,).
        spool_memory: The valves' play operator's output at the last :meth:`hold` (its memory),
            sampled once per control period and kept outside the state. Shape (n,).
        safe: Whether the period's command is the safe one (:meth:`hold_safe`).
        kink_window, step_rtol, step_atol: The step rule (:mod:`.stepping`).
    """

    def __init__(
        self,
        robot: RobotModel,
        parameters: HydraulicParameters,
        payload: PayloadSchedule | None = None,
        friction: JointFriction | None = None,
        cylinder: HydraulicCylinder | None = None,
    ):
        """Build the plant.

        Args:
            robot: The robot without payload.
            parameters: One actuator per joint, the valve, the fluid and the inner loop.
            payload: Payload profile; none when None.
            friction: Joint friction; none when None.
            cylinder: Kinematics of a cylinder joint; Table 1's when None.

        Raises:
            ConfigurationError: Not one actuator per joint, or a rotary joint without finite limits.
        """
        super().__init__(robot, payload, friction, ActuatorLimits.none(robot.nv))
        assembly.check_one_per_joint(parameters, robot)
        self.parameters = parameters
        low, high = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
        self.drives = assembly.drives(parameters, (low, high), cylinder)
        self.arrays = assembly.actuator_arrays(parameters.actuators, self.drives)
        assembly.check_pushes_both_ways(parameters, self.arrays)
        self.valve = ServoValve(parameters.valve)
        self.inner_loop = assembly.inner_loop(parameters, self.valve, self.arrays)
        self.seal_friction = assembly.seal_friction(parameters.actuators)
        self.oil = Oil.of(parameters.fluid)
        self.ports = port_valve_spec(parameters.port_valves)
        self.supply = supply.supply_spec(parameters.supply, parameters.fluid)
        self.kink_window, self.step_rtol = KINK_WINDOW, stepping.STEP_RTOL
        self.step_atol = stepping.STEP_ATOL
        self.reset(0.5 * (low + high), np.zeros(robot.nv))

    def __repr__(self) -> str:
        return assembly.describe(self)

    # -- state

    def split(self, x: Vector) -> tuple[Vector, Vector, Vector, Vector, Vector, Vector, Vector]:
        """``(q, v, c_a, c_b, x_v, x_v', p_s)`` views of a state vector (``p_s`` shape (1,))."""
        return split(self.nv, x)

    def kinematics(self, q: Vector) -> tuple[Vector, Vector]:
        """``(y, J)`` of every actuator at joint positions ``q``, eq. (3)-(4) and (6)."""
        return kinematics(self, q)

    def with_pressures(self, x: Vector, p_a: Vector, p_b: Vector) -> Vector:
        """A copy of state ``x`` whose chambers hold gauge pressures ``p_a, p_b`` [Pa] (contents set)."""
        return with_pressures(self, x, p_a, p_b)

    def pressures(self, x: Vector | None = None) -> tuple[Vector, Vector]:
        """Chamber pressures ``(p_a, p_b)`` [Pa] gauge at state ``x`` (the current one by default)."""
        x = self.state if x is None else x
        y, _ = kinematics(self, x[: self.nv])
        return pressures_in(self.oil, self.nv, x, *volumes(self.arrays, y))

    def reset(self, q: Vector, v: Vector, torque: Vector | None = None) -> None:
        """Start from joint state ``(q, v)`` with the chambers holding ``torque`` [N m].

        ``torque`` defaults to the plant's gravity torque ``G(q)`` with the loaded payload: the arm
        at rest on the bench, the valves centred. The torque command starts at the same value, the
        supply at :func:`~nnsmc_pin.plant.hydraulics.supply.start_pressure`, the ledger at zero.
        """
        q = np.asarray(q, dtype=float)
        if torque is None:
            torque = pin.computeGeneralizedGravity(self.model, self._data, q).copy()
        self.safe = False
        start = start_state(self, q, np.asarray(v, dtype=float), torque)
        self.restore_state(starting_state(start, torque))

    def final_state(self) -> HydraulicState:
        """The state a run leaves, as the kernel hands it back (:class:`.bench_spec.HydraulicState`)."""
        return HydraulicState(
            state=self.state.copy(),
            ledger=self.ledger.copy(),
            command=self.tau_ref.copy(),
            memory=self.spool_memory.copy(),
            loop_command=self.loop_command.copy(),
            loop_integral=self.loop_integral.copy(),
            sample=self._sample,
            step=self._step,
        )

    def restore_state(self, state: HydraulicState) -> None:
        """Take the state a kernel run ended with, as a Python run leaves the plant."""
        self.state, self.ledger = np.array(state.state), np.array(state.ledger)
        self.tau_ref, self.spool_memory = np.array(state.command), np.array(state.memory)
        self.loop_command = np.array(state.loop_command)
        self.loop_integral = np.array(state.loop_integral)
        self._sample = int(state.sample)
        self._step = float(state.step)  # the error-controlled step carried to the next period

    # -- right-hand side (:mod:`.rates`)

    def terms(self, x: Vector, tau_ref: Vector) -> HydraulicTerms:
        """Everything but the accelerations at state ``x`` under command ``tau_ref`` [N m]."""
        return rates.terms(self, x, tau_ref)

    def rhs(self, x: Vector, tau_ref: Vector, sign: Vector | None = None) -> Vector:
        """``x'`` at state ``x`` under the held torque command ``tau_ref`` [N m]. Shape (6 n + 1,).

        ``sign`` holds the sign of the Coulomb friction (:meth:`Plant.accel`), for linearizations.
        """
        return rates.rates(self, x, tau_ref, sign)[0]

    def pressure_rates(self, x: Vector, tau_ref: Vector) -> tuple[Vector, Vector]:
        """``(p_a', p_b')`` [Pa/s] at state ``x``: ``beta_e / V (c' sigma - V')`` (0 in vapour)."""
        return rates.pressure_rates(self, x, tau_ref)

    # -- the sampled loop's control period (the interface of Plant)

    def start(self, q: Vector, v: Vector) -> None:
        """Begin a sampled run at ``(q, v)``: the chambers hold ``G(q)``, the valves centred."""
        self.reset(q, v)

    def substeps_for(self, dt: float, requested: int) -> int:
        """The parameters' fixed RK4 ``substeps``, else 1 (:func:`.linear_analysis.substeps_for`).

        ``requested`` (the torque-source plant's setting) does not apply to the bench.

        Raises:
            StepTooStiffError: The probe's refusal of the run before it starts.
        """
        return linear_analysis.substeps_for(self, dt)

    def hold(self, tau_cmd: Vector, dt: float) -> Vector:
        """Hold ``tau_cmd`` [N m] as the inner loops' command; the torque delivered now [N m].

        The valves' play operator samples its memory here (:attr:`spool_memory`).
        """
        self.safe, self.tau_ref = False, np.array(tau_cmd, dtype=float)
        if self.loop_rate > 0.0:
            sample_loop(self, self.state)
            return self.terms(self.state, self.tau_ref).torque
        terms = self.terms(self.state, self.tau_ref)
        self.spool_memory = self.valve.played(terms.command, self.spool_memory)
        return terms.torque

    def hold_safe(self) -> Vector:
        """Hold the safe command for the period, in place of :meth:`hold`; the torque now [N m].

        In every inner-loop mode the valve commands are zero and the play's memory is centred (as a
        valve's centring spring does), so the spools settle at the centre: only leakage flows and the
        oil holds the arm. The next :meth:`hold` ends it.
        """
        self.safe = True
        self.spool_memory, self.loop_command = np.zeros(self.nv), np.zeros(self.nv)
        return self.terms(self.state, self.tau_ref).torque

    @property
    def loop_rate(self) -> float:
        """The torque loop's sampling rate [Hz]; 0 for a continuous one.

        Also 0 for a loop a user replaced with one that has no ``rate``.
        """
        return float(getattr(self.inner_loop, "rate", 0.0))

    def advance(self, t: float, q: Vector, v: Vector, dt: float, substeps: int) -> tuple[Vector, Vector]:
        """Advance ``dt`` [s] under the held command; the new ``(q, v)`` (:mod:`.stepping`).

        ``(q, v)`` are the joint part of the state; the rest is the plant's own, and the ledger
        integrates with it. ``substeps`` RK4 steps per loop sample with fixed ``[hydraulics]
        substeps``, else unused.

        Raises:
            StepTooStiffError: A period needs more than :data:`.stepping.MAX_STEPS` steps.
        """
        n, m = self.nv, self.state.size
        z, self._step = stepping.advance_period(self, q, v, dt, substeps, self._step)
        self.state, self.ledger = z[:m].copy(), z[m:].copy()
        return z[:n].copy(), z[n : 2 * n].copy()

    def too_many_steps(self, h: float, norm: float, dt: float) -> StepTooStiffError:
        """The refusal of a control period that took more than :data:`.stepping.MAX_STEPS` steps."""
        return stepping.too_many_steps(self, h, norm, dt)

    # -- signals (:mod:`.signals`)

    def signals(self) -> dict[str, Vector]:
        """The hydraulic signals of the current state, for the run's log (:data:`SIGNALS`)."""
        return signals.signals(self)

    def torque_capacity(self) -> TorqueCapacity:
        """The stall torques of the actuators (:mod:`.capacity`), from this plant's parts."""
        return assembly.torque_capacity(self)

    def logged_state(self, result: SimulationLog, row: int) -> Vector:
        """The state of a run's logged sample ``row``, as far as its log holds it."""
        return signals.logged_state(self.nv, result, row)

    def stored_energy(self, x: Vector | None = None) -> float:
        """Energy [J] stored in the oil and the accumulator's gas at state ``x`` (the current one)."""
        return signals.stored_energy(self, self.state if x is None else x)

    # -- linear analysis (:mod:`.linear_analysis`)

    def natural_frequencies(self, q: Vector) -> Vector:
        """Hydraulic natural frequency of each actuator at ``q`` [rad/s], the others held."""
        return linear_analysis.natural_frequencies(self, q)

    def chamber_stiffness(self, q: Vector) -> Vector:
        """Joint stiffness of the closed chambers [N m/rad] holding ``G(q)``."""
        return linear_analysis.chamber_stiffness(self, q)

    def jacobian_matrix(self, x: Vector, tau_ref: Vector) -> Vector:
        """``d rhs / d x`` by central differences, scaled per state. Shape (6 n + 1, 6 n + 1)."""
        return linear_analysis.jacobian_matrix(self, x, tau_ref)

    def fastest_eigenvalue(self, x: Vector, tau_ref: Vector) -> complex:
        """The eigenvalue of largest modulus of the linearized right-hand side [1/s]."""
        return linear_analysis.fastest_eigenvalue(self, x, tau_ref)

    # -- kernel records (:mod:`.bench_spec`)

    def kernel_spec(self, dt: float, steps: int) -> PlantSpec:
        """The rigid arm's kernel record (:meth:`Plant.kernel_spec`); the bench: :meth:`kernel_bench`."""
        return Plant.kernel_spec(self, dt, steps)

    def kernel_bench(self) -> HydraulicSpec:
        """What the kernel's ``hydraulic_plant.hpp`` reads (:func:`.bench_spec.kernel_bench`).

        Raises:
            KernelUnsupported: A part replaced or rebuilt apart from the plant.
        """
        return kernel_bench(self)
