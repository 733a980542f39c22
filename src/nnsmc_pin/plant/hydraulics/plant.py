"""The hydraulic plant: the rigid arm of :class:`~nnsmc_pin.plant.plant.Plant` driven by valves.

State vector, shape (6 n,) for n joints, in this order::

    x = (q [rad], v [rad/s], p_a [Pa], p_b [Pa], x_v [-], x_v' [1/s])

joint positions and velocities, the two chamber pressures of each actuator, and each valve's spool
position (fraction of full opening) and velocity.

Right-hand side (:meth:`HydraulicPlant.rhs`), with the torque command ``tau*`` held by the 1 kHz
controller:

1. actuator kinematics, eq. (3)-(6): ``y, J`` per joint (``y = q``, ``J = 1`` for a rotary drive;
   ``d3`` and the signed ``J_a3`` for the cylinder), ``y' = J v``;
2. chamber volumes ``V_a = V_0 + A_a (y - y_lo)``, ``V_b = V_0 + A_b (y_hi - y)``;
3. actuator torque ``tau = J (p_a A_a - p_b A_b - F_seal + F_stop)``, eq. (5), with the seals'
   friction (:mod:`.seal_friction`) and the end stops' contact;
4. arm: ``v' = M(q)^-1 (tau - tau_f - C v - G)``, eq. (1), by the rigid plant (payload, friction);
5. inner loop (:mod:`.inner_loop`): valve command ``u`` from ``tau*``, pressures and ``y'``;
6. valve flows and chambers (:mod:`.servo_valve`, :mod:`.chamber`): ``p_a', p_b'``, clamped;
7. spool: ``x_v'' = omega_v^2 (sat(w) - x_v) - 2 zeta omega_v x_v'``, slew-limited, with ``w`` the
   command through the valve's hysteresis (:mod:`.servo_valve`), whose memory the plant keeps
   outside the state (:attr:`HydraulicPlant.spool_memory`, updated once per period at ``hold``).

Integrator. Fixed-step RK4 inside each control period, with ``substeps`` steps. The pressure and
spool dynamics are stiff next to the arm's: the hydraulic natural frequencies
(:func:`natural_frequencies`, ``omega_h^2 = beta (A_a^2 / V_a + A_b^2 / V_b) J^2 / m_eff``) are a few
to a few tens of Hz, the spool's 80 Hz, and the fastest eigenvalue of the linearized right-hand
side (:func:`fastest_eigenvalue`) comes from the inner force loop closing through the spool.
RK4's stability region reaches ``|h lambda| = 2.78`` on the real axis and 2.83 on the imaginary
axis; :func:`choose_substeps` takes ``h |lambda|_max <= 0.5`` over a set of states, where RK4's
relative error per step is below ``(0.5)^5 / 120 = 2.6e-4`` for every mode: well inside the
stability region, so the step is set by accuracy, not stability. An implicit method would allow
longer steps, but the fast modes are not much faster than what the loop must resolve (the spool
and the force loop matter to the result), so RK4 at that step is both simple and accurate.

The states are the start and the start with every spool fully open either way
(:func:`probe_states`): at the start the spools are centred, so the valves' flow-pressure slope
``k_v x_e dg/dp`` is zero there and the pressure modes it makes (``beta / V`` times it, the fastest
mode once a spool opens, and proportional to ``beta``) would be missed; a choice from the start
alone let a run with ``beta`` x1000 go unstable as soon as its spools opened (issue 17). The probe
does not cover a chamber pressure within the laminar region of a rail (``|p_s - p| < 10 dp_tr``),
where the slope is largest; there the clamps of :mod:`.chamber` hold the pressure. Where the
choice exceeds :data:`MAX_SUBSTEPS`, :meth:`HydraulicPlant.substeps_for` refuses the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from nnsmc_pin.boundary import kernel_spec_of
from nnsmc_pin.exceptions import ConfigurationError, KernelUnsupported, StepTooStiffError
from nnsmc_pin.model.cylinder import HydraulicCylinder
from nnsmc_pin.model.params import ManipulatorParams
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.plant.actuators import ActuatorLimits
from nnsmc_pin.plant.friction import JointFriction
from nnsmc_pin.plant.hydraulics.actuator_arrays import ActuatorArrays
from nnsmc_pin.plant.hydraulics.capacity import TorqueCapacity
from nnsmc_pin.plant.hydraulics.chamber import FluidSpec, clamped_rate, pressure_rate, stored_mass
from nnsmc_pin.plant.hydraulics.cylinder_actuator import CylinderActuator, CylinderSpec
from nnsmc_pin.plant.hydraulics.end_stop import end_stop_force
from nnsmc_pin.plant.hydraulics.inner_loop import InnerLoop, InnerLoopSpec, actuator_force
from nnsmc_pin.plant.hydraulics.parameters import INNER_LOOP_MODES, HydraulicParameters
from nnsmc_pin.plant.hydraulics.rotary_actuator import RotaryActuator
from nnsmc_pin.plant.hydraulics.seal_friction import SealFrictionArrays, seal_friction_force
from nnsmc_pin.plant.hydraulics.servo_valve import ServoValve, ValveSpec
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.plant.plant import Plant, PlantSpec
from nnsmc_pin.plant.runge_kutta import rk4_state_step

Vector = NDArray[np.float64]

Actuator = RotaryActuator | CylinderActuator

STEP_ACCURACY = 0.5
"""Largest ``h |lambda|`` of the RK4 substeps, see the module docstring."""

MAX_SUBSTEPS = 512
"""The most RK4 substeps per control period :func:`choose_substeps` may ask for.

At 512 substeps the native kernel simulates the bench at about 1 s of wall time per simulated
second (1.1 s measured for an SMC run at 1 ms periods), and the Python engine about a hundred times
slower; a bench stiffer than that needs an implicit integrator, not more RK4 steps. The bench's own
parameters need 2, a 1 kHz valve 13, ``beta`` x100 about 110 and ``beta`` x1000 about 1090.
"""

STIFFNESS_PARAMETERS = (
    ("bulk_modulus", "Pa"),
    ("valve_frequency", "Hz"),
    ("force_bandwidth", "Hz"),
    ("supply_pressure", "Pa"),
)
"""The ``[hydraulics]`` keys that move the bench's fastest mode, with their units."""


SIGNALS = ("p_a", "p_b", "spool", "valve_command", "stop_torque", "valve_saturated")
"""The names of :meth:`HydraulicPlant.signals`, the extra signals of a run's log."""


@dataclass(frozen=True)
class HydraulicSpec:
    """The kernel record of the bench (``hydraulics/plant.hpp``).

    What the right-hand side reads, and the state :meth:`HydraulicPlant.start` gave, shape (6 nv,).
    """

    fluid: FluidSpec
    valve: ValveSpec
    inner_loop: InnerLoopSpec
    cylinder: CylinderSpec | None
    arrays: ActuatorArrays
    seal_friction: SealFrictionArrays
    initial_state: Vector


class HydraulicTerms(NamedTuple):
    """The intermediate quantities of one evaluation of the right-hand side; each shape (n,).

    Attributes:
        y: Actuator positions [rad or m].
        ydot: Actuator velocities [rad/s or m/s].
        jacobian: ``dy/dq`` [- or m/rad].
        volume_a: Chamber volumes a [m^3].
        volume_b: Chamber volumes b [m^3].
        torque: Delivered joint torques [N m], hydraulic less seal friction plus end stops.
        stop_torque: The end stops' share [N m].
        command: Valve commands ``u`` before saturation [-].
        flow_a: Valve flows into chambers a [m^3/s].
        flow_b: Valve flows into chambers b [m^3/s].
        leakage: Cross-port leakage flows, a to b [m^3/s].
        p_a_rate: ``p_a'`` [Pa/s], after the clamps.
        p_b_rate: ``p_b'`` [Pa/s], after the clamps.
    """

    y: Vector
    ydot: Vector
    jacobian: Vector
    volume_a: Vector
    volume_b: Vector
    torque: Vector
    stop_torque: Vector
    command: Vector
    flow_a: Vector
    flow_b: Vector
    leakage: Vector
    p_a_rate: Vector
    p_b_rate: Vector


class HydraulicPlant(Plant):
    """The arm of :class:`Plant` (payload, friction) driven by valve-controlled actuators.

    A :class:`Plant` whose torques are not ideal: :meth:`hold` takes the controller's torque command
    as the inner loops' reference, and :meth:`advance` integrates one control period under it and
    returns the joint state after it, with the hydraulic state (pressures, spools) kept in
    :attr:`state`. The torque-source limits of :class:`Plant` do not
    apply (``actuators`` is unlimited); the valves' saturation limits the torque instead.

    Attributes:
        parameters: The hydraulic parameters.
        drives: One actuator per joint.
        arrays: The actuators' constants as arrays over the joints.
        valve: The valves.
        inner_loop: The torque-to-valve loop.
        seal_friction: The seals' friction coefficients over the joints.
        state: The full state vector, see the module docstring. Shape (6 n,).
        spool_memory: The valves' play operator's output at the last :meth:`hold` (its memory),
            sampled once per control period and kept outside the state. Shape (n,).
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
        if len(parameters.actuators) != robot.nv:
            raise ConfigurationError(
                f"The hydraulic parameters {parameters.source!r} give {len(parameters.actuators)} "
                f"actuators but robot {robot.name!r} has {robot.nv} joints; give one "
                "[actuators.jointN] table per joint."
            )
        self.parameters = parameters
        cylinder = cylinder or HydraulicCylinder.from_params(ManipulatorParams())
        low, high = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
        drives: list[Actuator] = []
        for joint, actuator in enumerate(parameters.actuators):
            if actuator.kind == "cylinder":
                drives.append(CylinderActuator(actuator, cylinder))
            else:
                drives.append(RotaryActuator(actuator, (float(low[joint]), float(high[joint]))))
        self.drives = tuple(drives)
        actuators = parameters.actuators
        areas = np.array([a.areas for a in actuators])
        travel, stops = np.array([d.travel for d in drives]), np.array([d.stops for d in drives])
        self.arrays = ActuatorArrays(
            area_a=areas[:, 0].copy(),
            area_b=areas[:, 1].copy(),
            dead_volume=np.array([a.dead_volume for a in actuators]),
            leakage=np.array([a.leakage for a in actuators]),
            travel_low=travel[:, 0].copy(),
            travel_high=travel[:, 1].copy(),
            stop_low=stops[:, 0].copy(),
            stop_high=stops[:, 1].copy(),
            stop_stiffness=np.array([a.stop_stiffness for a in actuators]),
            stop_damping=np.array([a.stop_damping for a in actuators]),
            cylinders=tuple(j for j, d in enumerate(drives) if isinstance(d, CylinderActuator)),
        )
        self.valve = ServoValve(parameters.valve)
        self.inner_loop = InnerLoop(
            self.valve,
            parameters.inner_loop.mode,
            2.0 * math.pi * parameters.inner_loop.force_bandwidth,
            parameters.fluid,
            self.arrays,
            parameters.inner_loop.flow_feedforward,
        )
        self.seal_friction = SealFrictionArrays(
            *(
                np.array([getattr(a, f"seal_{name}") for a in actuators])
                for name in SealFrictionArrays._fields
            )
        )
        self.tau_ref = np.zeros(robot.nv)
        self.spool_memory = np.zeros(robot.nv)
        self.state = np.zeros(6 * robot.nv)
        self.reset(0.5 * (low + high), np.zeros(robot.nv))

    def __repr__(self) -> str:
        p = self.parameters
        return (
            f"HydraulicPlant(robot={self.robot.name!r}, parameters={p.source!r}, "
            f"supply_pressure={p.fluid.supply_pressure:g}, bulk_modulus={p.fluid.bulk_modulus:g}, "
            f"valve_frequency={p.valve.natural_frequency:g}, inner_loop={p.inner_loop.mode!r}, "
            f"force_bandwidth={p.inner_loop.force_bandwidth:g}, "
            f"kinds={[a.kind for a in p.actuators]}, payload_masses={self.payload.masses.tolist()})"
        )

    # -- state -----------------------------------------------------------------------------------

    def split(self, x: Vector) -> tuple[Vector, Vector, Vector, Vector, Vector, Vector]:
        """``(q, v, p_a, p_b, x_v, x_v')`` views of a state vector."""
        n = self.nv
        return x[:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n : 4 * n], x[4 * n : 5 * n], x[5 * n :]

    def holding_pressures(self, q: Vector, torque: Vector) -> tuple[Vector, Vector]:
        """Chamber pressures [Pa] that deliver ``torque`` [N m] at ``q``, around mid pressure."""
        _, jacobian = self.kinematics(q)
        fluid = self.parameters.fluid
        mid = 0.5 * (fluid.supply_pressure + fluid.tank_pressure)
        force = actuator_force(np.asarray(torque, dtype=float), jacobian)
        a_a, a_b = self.arrays.area_a, self.arrays.area_b
        shift = (force - mid * (a_a - a_b)) / (a_a + a_b)
        low, high = fluid.tank_pressure, fluid.supply_pressure
        return np.clip(mid + shift, low, high), np.clip(mid - shift, low, high)

    def reset(self, q: Vector, v: Vector, torque: Vector | None = None) -> None:
        """Start from joint state ``(q, v)`` with the chambers holding ``torque`` [N m].

        ``torque`` defaults to the plant's gravity torque ``G(q)`` with the loaded payload: the arm
        at rest on the bench, the valves centred. The torque command starts at the same value.
        """
        q = np.asarray(q, dtype=float)
        if torque is None:
            torque = pin.computeGeneralizedGravity(self.model, self._data, q).copy()
        p_a, p_b = self.holding_pressures(q, torque)
        n = self.nv
        self.state = np.concatenate((q, np.asarray(v, dtype=float), p_a, p_b, np.zeros(2 * n)))
        self.tau_ref = np.array(torque, dtype=float)
        self.spool_memory = np.zeros(n)

    # -- right-hand side -------------------------------------------------------------------------

    def kinematics(self, q: Vector) -> tuple[Vector, Vector]:
        """``(y, J)`` of every actuator at joint positions ``q``, eq. (3)-(4) and (6)."""
        y = np.array(q, dtype=float)
        jacobian = np.ones(self.nv)
        for joint in self.arrays.cylinders:
            y[joint], jacobian[joint] = self.drives[joint].kinematics(float(q[joint]))
        return y, jacobian

    def terms(self, x: Vector, tau_ref: Vector) -> HydraulicTerms:
        """Everything but the accelerations at state ``x`` under command ``tau_ref`` [N m]."""
        q, v, p_a, p_b, x_v, _ = self.split(x)
        fluid = self.parameters.fluid
        y, jacobian = self.kinematics(q)
        ydot = jacobian * v
        arrays = self.arrays
        a_a, a_b, dead = arrays.area_a, arrays.area_b, arrays.dead_volume
        # floor at half the dead volume: only a run deep inside a stop gets there
        volume_a = np.maximum(dead + a_a * (y - arrays.travel_low), 0.5 * dead)
        volume_b = np.maximum(dead + a_b * (arrays.travel_high - y), 0.5 * dead)
        stop = end_stop_force(
            y, ydot, arrays.stop_low, arrays.stop_high, arrays.stop_stiffness, arrays.stop_damping
        )
        seal = seal_friction_force(self.seal_friction, ydot, p_a, p_b)
        torque = jacobian * (a_a * p_a - a_b * p_b - seal + stop)  # eq. (5)
        command = self.inner_loop.command(tau_ref, jacobian, ydot, p_a, p_b, volume_a, volume_b)
        ps, pt = fluid.supply_pressure, fluid.tank_pressure
        flow_a, flow_b = self.valve.flows(x_v, p_a, p_b, ps, pt)
        leakage = arrays.leakage * (p_a - p_b)
        beta = fluid.bulk_modulus
        rate_a = pressure_rate(beta, volume_a, flow_a, a_a * ydot, leakage)
        rate_b = pressure_rate(beta, volume_b, flow_b, -a_b * ydot, -leakage)
        return HydraulicTerms(
            y,
            ydot,
            jacobian,
            volume_a,
            volume_b,
            torque,
            jacobian * stop,
            command,
            flow_a,
            flow_b,
            leakage,
            clamped_rate(p_a, rate_a, pt, ps),
            clamped_rate(p_b, rate_b, pt, ps),
        )

    def rhs(self, x: Vector, tau_ref: Vector, sign: Vector | None = None) -> Vector:
        """``x'`` of the state ``x`` under the held torque command ``tau_ref`` [N m]. Shape (6 n,).

        ``sign`` holds the sign of the Coulomb friction (:meth:`Plant.accel`), for linearizations.
        """
        q, v, _, _, x_v, x_v_rate = self.split(x)
        terms = self.terms(x, tau_ref)
        acceleration = self.accel(q, v, terms.torque, sign)
        target = self.valve.played(terms.command, self.spool_memory)
        spool = self.valve.spool_acceleration(target, x_v, x_v_rate)
        return np.concatenate((v, acceleration, terms.p_a_rate, terms.p_b_rate, x_v_rate, spool))

    # -- the sampled loop's control period (the interface of Plant) --------------------------------

    def start(self, q: Vector, v: Vector) -> None:
        """Begin a sampled run at ``(q, v)``: the chambers hold ``G(q)``, the valves centred."""
        self.reset(q, v)

    def substeps_for(self, dt: float, requested: int) -> int:
        """RK4 steps per control period: the parameters' ``substeps``, else :func:`choose_substeps`.

        ``requested`` (the torque-source plant's setting) does not apply to the bench, whose step
        is set by its stiff pressure dynamics. The choice is made from the current state (the
        run's start) and its :func:`probe_states`.

        Raises:
            ConfigurationError: The choice exceeds :data:`MAX_SUBSTEPS`; the message names the
                bench's stiffness parameters, their values and the substeps they need.
        """
        if self.parameters.substeps is not None:
            return self.parameters.substeps
        fastest = fastest_mode(self, [self.state])
        substeps = substeps_of(fastest, dt)
        if substeps > MAX_SUBSTEPS:
            raise StepTooStiffError(
                f"The hydraulic bench at {self.stiffness_settings()} needs {substeps} RK4 substeps "
                f"per {dt:g} s control period ({substeps_reason(fastest)}), more than the "
                f"{MAX_SUBSTEPS} it may choose. {SUBSTEPS_FIX}",
                substeps,
                MAX_SUBSTEPS,
                fastest,
                dt,
            )
        return substeps

    def stiffness_settings(self) -> str:
        """The :data:`STIFFNESS_PARAMETERS` of the bench as ``"name = value unit"``, joined."""
        p = self.parameters
        values = (
            p.fluid.bulk_modulus,
            p.valve.natural_frequency,
            p.inner_loop.force_bandwidth,
            p.fluid.supply_pressure,
        )
        return ", ".join(
            f"{name} = {value:g} {unit}"
            for (name, unit), value in zip(STIFFNESS_PARAMETERS, values, strict=True)
        )

    def hold(self, tau_cmd: Vector, dt: float) -> Vector:
        """Hold ``tau_cmd`` [N m] as the inner loops' command; the torque delivered now [N m].

        The valves' play operator samples its memory here (:attr:`spool_memory`).
        """
        self.tau_ref = np.array(tau_cmd, dtype=float)
        terms = self.terms(self.state, self.tau_ref)
        self.spool_memory = self.valve.played(terms.command, self.spool_memory)
        return terms.torque

    def advance(self, t: float, q: Vector, v: Vector, dt: float, substeps: int) -> tuple[Vector, Vector]:
        """Advance ``dt`` [s] under the held command in ``substeps`` RK4 steps; the new ``(q, v)``.

        ``(q, v)`` are the joint part of the state (the ones the last period returned); the
        pressures and spools are the plant's own.
        """
        tau_ref = self.tau_ref
        n = self.nv
        x = self.state
        x[:n], x[n : 2 * n] = q, v
        h = dt / substeps

        def rate(_: float, x: Vector) -> Vector:  # the command is held over the period
            return self.rhs(x, tau_ref)

        for j in range(substeps):
            x = rk4_state_step(rate, t + j * h, x, h)
            self._clamp(x)
        self.state = x
        return x[:n].copy(), x[n : 2 * n].copy()

    def _clamp(self, x: Vector) -> None:
        """Keep the pressures in ``[p_t, p_s]`` after a step (the clamps of :mod:`.chamber`)."""
        n, fluid = self.nv, self.parameters.fluid
        np.clip(x[2 * n : 4 * n], fluid.tank_pressure, fluid.supply_pressure, out=x[2 * n : 4 * n])

    def signals(self) -> dict[str, Vector]:
        """The hydraulic signals of the current state, for the run's log; each shape (n,).

        ``p_a, p_b`` [Pa], ``spool`` [-] (``x_v``), ``valve_command`` [-] (``u``, unsaturated),
        ``stop_torque`` [N m] and ``valve_saturated`` (1 where ``|u| >= 1``).
        """
        _, _, p_a, p_b, x_v, _ = self.split(self.state)
        terms = self.terms(self.state, self.tau_ref)
        values = (
            p_a.copy(),
            p_b.copy(),
            x_v.copy(),
            terms.command,
            terms.stop_torque,
            (np.abs(terms.command) >= 1.0).astype(float),
        )
        return dict(zip(SIGNALS, values, strict=True))

    def torque_capacity(self) -> TorqueCapacity:
        """The stall torques of the actuators (:mod:`.capacity`), from this plant's parts."""
        fluid, arrays = self.parameters.fluid, self.arrays
        cylinders = arrays.cylinders
        hinges = None
        if cylinders:
            c = self.drives[cylinders[0]].cylinder  # type: ignore[union-attr]
            hinges = (c.d0, c.d1, c.d2, c.q3_max)
        return TorqueCapacity(
            fluid.supply_pressure,
            fluid.tank_pressure,
            arrays.area_a.copy(),
            arrays.area_b.copy(),
            cylinders[0] if cylinders else None,
            hinges,
        )

    def delivered_torque(self) -> Vector:
        """The joint torques [N m] the actuators deliver at the current state. Shape (n,)."""
        return self.terms(self.state, self.tau_ref).torque

    def stored_oil(self, x: Vector | None = None) -> float:
        """Oil mass in all chambers [kg] at state ``x`` (the current one by default)."""
        x = self.state if x is None else x
        terms = self.terms(x, self.tau_ref)
        _, _, p_a, p_b, _, _ = self.split(x)
        fluid = self.parameters.fluid
        rho, beta = fluid.density, fluid.bulk_modulus
        return float(
            stored_mass(rho, beta, terms.volume_a, p_a).sum()
            + stored_mass(rho, beta, terms.volume_b, p_b).sum()
        )

    # -- frequencies and step --------------------------------------------------------------------

    def natural_frequencies(self, q: Vector) -> Vector:
        """Hydraulic natural frequency of each actuator at ``q`` [rad/s], the others held.

        ``omega_h = sqrt(beta (A_a^2 / V_a + A_b^2 / V_b) J^2 / M_ii(q))`` (Merritt 1967: the
        chambers' oil springs on the joint's own inertia; ``4 beta A^2 / V_t`` for a symmetric
        actuator at mid stroke). Shape (n,).
        """
        q = np.asarray(q, dtype=float)
        stiffness = self.chamber_stiffness(q)
        inertia = np.diag(pin.crba(self.model, self._data, q)).copy()
        return np.sqrt(stiffness / inertia)

    def chamber_stiffness(self, q: Vector) -> Vector:
        """Joint stiffness of the closed chambers [N m/rad]: ``beta (A_a^2/V_a + A_b^2/V_b) J^2``."""
        y, jacobian = self.kinematics(np.asarray(q, dtype=float))
        arrays = self.arrays
        a_a, a_b = arrays.area_a, arrays.area_b
        volume_a = arrays.dead_volume + a_a * (y - arrays.travel_low)
        volume_b = arrays.dead_volume + a_b * (arrays.travel_high - y)
        beta = self.parameters.fluid.bulk_modulus
        linear = beta * (a_a**2 / volume_a + a_b**2 / volume_b)
        return linear * jacobian**2

    def jacobian_matrix(self, x: Vector, tau_ref: Vector) -> Vector:
        """``d rhs / d x`` by central differences, scaled per state. Shape (6 n, 6 n).

        The Coulomb friction's sign is held at ``sign(v)``: its jump at ``v = 0`` has no slope.
        """
        n = x.size
        sign = np.sign(x[self.nv : 2 * self.nv])
        scale = np.concatenate(
            (np.full(2 * self.nv, 1e-6), np.full(2 * self.nv, 1e2), np.full(2 * self.nv, 1e-6))
        )
        matrix = np.empty((n, n))
        for i in range(n):
            step = np.zeros(n)
            step[i] = scale[i]
            forward, backward = self.rhs(x + step, tau_ref, sign), self.rhs(x - step, tau_ref, sign)
            matrix[:, i] = (forward - backward) / (2 * scale[i])
        return matrix

    def fastest_eigenvalue(self, x: Vector, tau_ref: Vector) -> complex:
        """The eigenvalue of largest modulus of the linearized right-hand side [1/s]."""
        values = np.linalg.eigvals(self.jacobian_matrix(x, tau_ref))
        return complex(values[np.argmax(np.abs(values))])

    def kernel_spec(self, dt: float, steps: int) -> PlantSpec:
        """The rigid arm's kernel record (:meth:`Plant.kernel_spec`); the bench: :meth:`kernel_bench`."""
        return Plant.kernel_spec(self, dt, steps)

    def kernel_bench(self) -> HydraulicSpec:
        """What the kernel's ``hydraulics/plant.hpp`` reads, from the started plant.

        The kernel takes one valve, one fluid, one set of actuator arrays and one cylinder
        geometry, as this class builds them; parts replaced or rebuilt apart from the plant are
        Python code, or differ from what the kernel would be given.

        Raises:
            KernelUnsupported: Such a part.
        """
        loop = self.inner_loop
        for part, builtin in ((self.valve, ServoValve), (loop, InnerLoop)):
            if type(part) is not builtin:
                raise KernelUnsupported(
                    f"the hydraulic plant's {type(part).__name__} is not the built-in {builtin.__name__}"
                )
        drives = self.drives
        if any(type(drive) not in (RotaryActuator, CylinderActuator) for drive in drives):
            raise KernelUnsupported(
                "a hydraulic actuator is not a built-in RotaryActuator or CylinderActuator"
            )
        fluid, arrays = self.parameters.fluid, self.arrays
        cylinders = [drive for drive in drives if isinstance(drive, CylinderActuator)]
        consistent = (  # the inner loop reads the plant's own parts, and one cylinder geometry
            loop.mode in INNER_LOOP_MODES
            and loop.valve is self.valve
            and loop.fluid is fluid
            and loop.arrays is arrays
            and len({drive.cylinder for drive in cylinders}) <= 1
        )
        if not consistent:
            raise KernelUnsupported(
                "the hydraulic plant's inner loop, valve or cylinders were changed apart from the "
                "plant; build a HydraulicPlant from changed HydraulicParameters instead"
            )
        return HydraulicSpec(
            FluidSpec(fluid.supply_pressure, fluid.tank_pressure, fluid.bulk_modulus),
            kernel_spec_of(self.valve, "the hydraulic plant's"),
            kernel_spec_of(loop, "the hydraulic plant's"),
            kernel_spec_of(cylinders[0], "the hydraulic plant's") if cylinders else None,
            arrays,
            self.seal_friction,
            self.state,
        )


SUBSTEPS_FIX = (
    "Lower the setting that was raised, or set [hydraulics] substeps to that count to run it "
    "anyway (slowly: the step is RK4's, and the bench's stiffest modes want an implicit method)."
)
"""How to fix a refusal of :meth:`HydraulicPlant.substeps_for`."""


def probe_states(plant: HydraulicPlant, x: Vector) -> list[Vector]:
    """``x`` and ``x`` with every spool at full opening, +1 and -1; see the module docstring."""
    n = plant.nv
    states = [x]
    for opening in (1.0, -1.0):
        opened = x.copy()
        opened[4 * n : 5 * n] = opening
        states.append(opened)
    return states


def fastest_mode(plant: HydraulicPlant, states: list[Vector]) -> float:
    """``|lambda|_max`` [1/s] over ``states`` and their :func:`probe_states`.

    Each state is linearized with the command that holds it (its own delivered torque), so the
    inner loop's poles are included.
    """
    fastest = 0.0
    for state in states:
        for x in probe_states(plant, state):
            torque = plant.terms(x, np.zeros(plant.nv)).torque
            fastest = max(fastest, abs(plant.fastest_eigenvalue(x, torque)))
    return fastest


def substeps_of(fastest: float, dt: float) -> int:
    """RK4 substeps per period ``dt`` [s] with ``h |lambda| <= 0.5`` for ``|lambda| = fastest`` [1/s]."""
    return max(1, math.ceil(dt * fastest / STEP_ACCURACY))


def substeps_reason(fastest: float) -> str:
    """Why a refusal's count: the fastest mode and the accuracy bound, in words."""
    return f"its fastest mode, |lambda| = {fastest:.3g} 1/s, at h |lambda| <= {STEP_ACCURACY}"


def choose_substeps(plant: HydraulicPlant, states: list[Vector], dt: float) -> int:
    """RK4 substeps per period ``dt`` [s] with ``h |lambda|_max <= 0.5`` (:func:`fastest_mode`)."""
    return substeps_of(fastest_mode(plant, states), dt)
