"""The hydraulic plant: the rigid arm of :class:`~nnsmc_pin.plant.plant.Plant` driven by valves.

State vector, shape (6 n + 1,) for n joints, in this order::

    x = (q [rad], v [rad/s], c_a [m^3], c_b [m^3], x_v [-], x_v' [1/s], p_s [Pa])

joint positions and velocities, the oil contents of each actuator's two chambers (:mod:`.chamber`:
the pressures are functions of contents and volumes), each valve's spool position (fraction of
full opening) and velocity, and the supply pressure (:mod:`.supply`).

Right-hand side (:meth:`HydraulicPlant.rhs`), with the torque command ``tau*`` held by the 1 kHz
controller:

1. actuator kinematics, eq. (3)-(6): ``y, J`` per joint (``y = q``, ``J = 1`` for a rotary drive;
   ``d3`` and the signed ``J_a3`` for the cylinder), ``y' = J v``;
2. chamber volumes ``V_a = V_0 + A_a (y - y_lo)``, ``V_b = V_0 + A_b (y_hi - y)``, and the
   pressures ``p = p(V / c)`` of the oil with its air (:mod:`.chamber`);
3. actuator torque ``tau = J (p_a A_a - p_b A_b - F_seal + F_stop)``, eq. (5), with the seals'
   friction (:mod:`.seal_friction`) and the end stops' contact;
4. arm: ``v' = M(q)^-1 (tau - tau_f - C v - G)``, eq. (1), by the rigid plant (payload, friction);
5. inner loop (:mod:`.inner_loop`): valve command ``u`` from ``tau*``, pressures and ``y'``;
6. valve flows (:mod:`.servo_valve`), leakage and port valves (:mod:`.port_valves`): the
   contents' rates ``c_a' = Q_a - Q_l - Q_relief,a + Q_check,a`` (and b's);
7. spool: ``x_v'' = omega_v^2 (sat(w) - x_v) - 2 zeta omega_v x_v'``, slew-limited, with ``w`` the
   command through the valve's hysteresis (:mod:`.servo_valve`), whose memory the plant keeps
   outside the state (:attr:`HydraulicPlant.spool_memory`, updated once per period at ``hold``);
8. supply (:mod:`.supply`): ``p_s'`` from the pump, its relief valve and the valves' draw;
9. the ledger's rates (:mod:`.balances`): every element's oil and energy.

Integrator. By default, Dormand-Prince 5(4) steps under error control inside each control period
(:data:`STEP_RTOL`, :data:`STEP_ATOL`), so the step follows the bench's stiffness as it changes
along the run: long where the valves are nearly closed, short where a relief or check valve opens
or a chamber's air makes its pressure soft, and a run is accurate wherever it runs. The explicit
method's cost grows with the stiffest mode (its real-axis stability bound is ``h |lambda| <=
3.3``); a run that would need more than :data:`MAX_STEPS` steps in one control period refuses with
:class:`~nnsmc_pin.exceptions.StepTooStiffError`, before it starts where the probe below sees it.

``[hydraulics] substeps`` fixes the integration instead to that many RK4 steps per period (the
former method, without error control); :func:`choose_substeps` proposes a count. The pressure and
spool dynamics are stiff next to the arm's: the hydraulic natural frequencies
(:func:`natural_frequencies`, ``omega_h^2 = beta (A_a^2 / V_a + A_b^2 / V_b) J^2 / m_eff``) are a few
to a few tens of Hz, the spool's 80 Hz, and the fastest eigenvalue of the linearized right-hand
side (:func:`fastest_eigenvalue`) comes from the inner force loop closing through the spool.
RK4's stability region reaches ``|h lambda| = 2.78`` on the real axis and 2.83 on the imaginary
axis; :func:`choose_substeps` takes ``h |lambda|_max <= 0.5`` over a set of states, where RK4's
relative error per step is below ``(0.5)^5 / 120 = 2.6e-4`` for every mode: well inside the
stability region, so the step is set by accuracy, not stability.

The probe's states are the start and the start with every spool fully open either way
(:func:`probe_states`): at the start the spools are centred, so the valves' flow-pressure slope
``k_v x_e dg/dp`` is zero there and the pressure modes it makes (``beta / V`` times it, the fastest
mode once a spool opens, and proportional to ``beta``) would be missed; a choice from the start
alone let a run with ``beta`` x1000 go unstable as soon as its spools opened (issue 17). The probe
does not cover a chamber pressure within the laminar region of a rail (``|p_s - p| < 10 dp_tr``)
or an open relief or check valve, where the slopes are larger: the error-controlled steps meet
those as they come. Where the probe's stability-bound count exceeds :data:`MAX_STEPS`,
:meth:`HydraulicPlant.substeps_for` refuses the run before it starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Protocol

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
from nnsmc_pin.plant.hydraulics import supply
from nnsmc_pin.plant.hydraulics.actuator_arrays import ActuatorArrays
from nnsmc_pin.plant.hydraulics.balances import (
    ENERGIES,
    OIL_FLOWS,
    ledger_signals,
    ledger_size,
)
from nnsmc_pin.plant.hydraulics.capacity import TorqueCapacity
from nnsmc_pin.plant.hydraulics.chamber import FluidSpec, Oil
from nnsmc_pin.plant.hydraulics.cylinder_actuator import CylinderActuator, CylinderSpec
from nnsmc_pin.plant.hydraulics.end_stop import end_stop_force
from nnsmc_pin.plant.hydraulics.inner_loop import InnerLoop, InnerLoopSpec, actuator_force
from nnsmc_pin.plant.hydraulics.parameters import INNER_LOOP_MODES, HydraulicParameters
from nnsmc_pin.plant.hydraulics.port_valves import (
    PortValveSpec,
    check_flow,
    port_valve_spec,
    relief_flow,
)
from nnsmc_pin.plant.hydraulics.rotary_actuator import RotaryActuator
from nnsmc_pin.plant.hydraulics.seal_friction import SealFrictionArrays, seal_friction_force
from nnsmc_pin.plant.hydraulics.sensor_noise import pressure_noise
from nnsmc_pin.plant.hydraulics.servo_valve import ServoValve, ValveSpec
from nnsmc_pin.plant.hydraulics.supply import SupplySpec
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.plant.plant import Plant, PlantSpec
from nnsmc_pin.plant.runge_kutta import DP5_STABILITY_LIMIT, DP45_A, DP45_B, DP45_E

Vector = NDArray[np.float64]

Actuator = RotaryActuator | CylinderActuator


class SimulationLog(Protocol):
    """What :meth:`HydraulicPlant.logged_state` reads of a run's result."""

    q: Vector
    v: Vector
    signals: dict[str, Vector]


STEP_ACCURACY = 0.5
"""Largest ``h |lambda|`` of the RK4 substeps, see the module docstring."""

STEP_RTOL = 1e-7
"""Relative tolerance of the bench's error-controlled steps."""

STEP_ATOL = (1e-9, 1e-6, 1e-14, 1e-8, 1e-5, 1.0)
"""Absolute tolerances of the error-controlled steps per block of the state: positions [rad],
velocities [rad/s], oil contents [m^3] (a pressure error of about 1 Pa in the smallest chamber),
spool positions [-] and velocities [1/s], and the supply pressure [Pa]."""

MAX_STEPS = 4096
"""The most error-controlled steps one control period may take; more refuses the run."""

_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 5.0
"""The step-size rule of the error-controlled steps: ``h min(5, max(0.2, 0.9 norm^(-1/5)))``."""

STIFFNESS_PARAMETERS = (
    ("bulk_modulus", "Pa"),
    ("valve_frequency", "Hz"),
    ("force_bandwidth", "Hz"),
    ("supply_pressure", "Pa"),
)
"""The ``[hydraulics]`` keys that move the bench's fastest mode, with their units."""


SIGNALS = (
    "p_a",
    "p_b",
    "spool",
    "valve_command",
    "stop_torque",
    "valve_saturated",
    "content_a",
    "content_b",
    *(f"oil_{name}" for name in OIL_FLOWS),
    *(f"energy_{name}" for name in ENERGIES),
    "supply",
)
"""The names of :meth:`HydraulicPlant.signals`, the extra signals of a run's log; ``supply`` has
the columns of :data:`~nnsmc_pin.plant.hydraulics.balances.SUPPLY_SIGNAL`, the others one per
joint."""


@dataclass(frozen=True)
class StepSpec:
    """The kernel record of the bench's integration (``hydraulics/plant.hpp``).

    Fixed RK4 substeps per period (0: error-controlled Dormand-Prince steps), the relative
    tolerance, the absolute tolerance per state entry, and the most steps per period.
    """

    substeps: int
    rtol: float
    atol: Vector
    max_steps: int


@dataclass(frozen=True)
class HydraulicSpec:
    """The kernel record of the bench (``hydraulics/plant.hpp``).

    What the right-hand side reads, and the state :meth:`HydraulicPlant.start` gave, shape (6 nv + 1,).
    """

    fluid: FluidSpec
    valve: ValveSpec
    inner_loop: InnerLoopSpec
    cylinder: CylinderSpec | None
    arrays: ActuatorArrays
    seal_friction: SealFrictionArrays
    ports: PortValveSpec
    supply: SupplySpec
    stepping: StepSpec
    initial_state: Vector


class HydraulicTerms(NamedTuple):
    """The intermediate quantities of one evaluation of the right-hand side; each shape (n,).

    Attributes:
        y: Actuator positions [rad or m].
        ydot: Actuator velocities [rad/s or m/s].
        jacobian: ``dy/dq`` [- or m/rad].
        volume_a: Chamber volumes a [m^3].
        volume_b: Chamber volumes b [m^3].
        p_a: Chamber pressures a [Pa] gauge.
        p_b: Chamber pressures b [Pa] gauge.
        torque: Delivered joint torques [N m], hydraulic less seal friction plus end stops.
        stop_torque: The end stops' share [N m].
        command: Valve commands ``u`` before saturation [-].
        flow_a: Valve flows into chambers a [m^3/s].
        flow_b: Valve flows into chambers b [m^3/s].
        leakage: Cross-port leakage flows, a to b [m^3/s].
        content_a_rate: ``c_a'`` [m^3/s], the net inflow of chamber a.
        content_b_rate: ``c_b'`` [m^3/s].
        supply_rate: ``p_s'`` [Pa/s], shape (1,).
        ledger_rate: The ledger's rates (:mod:`.balances`), shape (13 n + 4,).
    """

    y: Vector
    ydot: Vector
    jacobian: Vector
    volume_a: Vector
    volume_b: Vector
    p_a: Vector
    p_b: Vector
    torque: Vector
    stop_torque: Vector
    command: Vector
    flow_a: Vector
    flow_b: Vector
    leakage: Vector
    content_a_rate: Vector
    content_b_rate: Vector
    supply_rate: Vector
    ledger_rate: Vector


class HydraulicPlant(Plant):
    """The arm of :class:`Plant` (payload, friction) driven by valve-controlled actuators.

    A :class:`Plant` whose torques are not ideal: :meth:`hold` takes the controller's torque command
    as the inner loops' reference, and :meth:`advance` integrates one control period under it and
    returns the joint state after it, with the hydraulic state (oil contents, spools, supply) kept
    in :attr:`state` and the oil and energy each element passed in :attr:`ledger`. The torque-source
    limits of :class:`Plant` do not
    apply (``actuators`` is unlimited); the valves' saturation limits the torque instead.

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
        fluid = parameters.fluid
        for joint, (a_a, a_b) in enumerate(zip(self.arrays.area_a, self.arrays.area_b, strict=True)):
            extend = a_a * fluid.supply_pressure - a_b * fluid.tank_pressure
            retract = a_b * fluid.supply_pressure - a_a * fluid.tank_pressure
            if not (extend > 0.0 and retract > 0.0):
                raise ConfigurationError(
                    f"{parameters.source or 'The hydraulic parameters'}: joint {joint + 1}'s "
                    f"actuator cannot push both ways at tank_pressure = {fluid.tank_pressure:g} Pa "
                    f"and supply_pressure = {fluid.supply_pressure:g} Pa (stall forces {extend:g} "
                    f"and {-retract:g}); lower the tank pressure below A_b / A_a = "
                    f"{a_b / a_a:.3g} of the supply's."
                )
        self.valve = ServoValve(parameters.valve)
        self.inner_loop = InnerLoop(
            self.valve,
            parameters.inner_loop.mode,
            2.0 * math.pi * parameters.inner_loop.force_bandwidth,
            parameters.fluid,
            self.arrays,
            parameters.inner_loop.flow_feedforward,
            parameters.inner_loop.rate,
            parameters.inner_loop.pressure_noise,
            parameters.inner_loop.integral_time,
            parameters.inner_loop.noise_seed,
        )
        self.seal_friction = SealFrictionArrays(
            **{
                name: np.array([getattr(a, f"seal_{name}") for a in actuators])
                for name in SealFrictionArrays._fields
            }
        )
        self.oil = Oil.of(parameters.fluid)
        self.ports = port_valve_spec(parameters.port_valves)
        self.supply = supply.supply_spec(parameters.supply, parameters.fluid)
        self.tau_ref = np.zeros(robot.nv)
        self.spool_memory = np.zeros(robot.nv)
        self.state = np.zeros(6 * robot.nv + 1)
        self.ledger = np.zeros(ledger_size(robot.nv))
        self._step = math.inf  # the error-controlled step carried from one period to the next
        self.reset(0.5 * (low + high), np.zeros(robot.nv))

    def __repr__(self) -> str:
        p = self.parameters
        return (
            f"HydraulicPlant(robot={self.robot.name!r}, parameters={p.source!r}, "
            f"supply_pressure={p.fluid.supply_pressure:g}, bulk_modulus={p.fluid.bulk_modulus:g}, "
            f"valve_frequency={p.valve.natural_frequency:g}, inner_loop={p.inner_loop.mode!r}, "
            f"force_bandwidth={p.inner_loop.force_bandwidth:g}, "
            f"air_fraction={p.fluid.air_fraction:g}, supply={p.supply.model!r}, "
            f"port_relief={p.port_valves.relief_flow > 0.0}, "
            f"check_valves={p.port_valves.check_flow > 0.0}, "
            f"kinds={[a.kind for a in p.actuators]}, payload_masses={self.payload.masses.tolist()})"
        )

    # -- state -----------------------------------------------------------------------------------

    def split(self, x: Vector) -> tuple[Vector, Vector, Vector, Vector, Vector, Vector, Vector]:
        """``(q, v, c_a, c_b, x_v, x_v', p_s)`` views of a state vector (``p_s`` shape (1,))."""
        n = self.nv
        return (
            x[:n],
            x[n : 2 * n],
            x[2 * n : 3 * n],
            x[3 * n : 4 * n],
            x[4 * n : 5 * n],
            x[5 * n : 6 * n],
            x[6 * n :],
        )

    def volumes(self, y: Vector) -> tuple[Vector, Vector]:
        """Chamber volumes ``(V_a, V_b)`` [m^3] at actuator positions ``y``.

        Floored at half the dead volume: only a run deep inside a stop gets there.
        """
        arrays = self.arrays
        dead = arrays.dead_volume
        volume_a = np.maximum(dead + arrays.area_a * (y - arrays.travel_low), 0.5 * dead)
        volume_b = np.maximum(dead + arrays.area_b * (arrays.travel_high - y), 0.5 * dead)
        return volume_a, volume_b

    def with_pressures(self, x: Vector, p_a: Vector, p_b: Vector) -> Vector:
        """A copy of state ``x`` whose chambers hold gauge pressures ``p_a, p_b`` [Pa] (contents set)."""
        x = np.array(x, dtype=float)
        n = self.nv
        y, _ = self.kinematics(x[:n])
        volume_a, volume_b = self.volumes(y)
        oil = self.oil
        x[2 * n : 3 * n] = volume_a / oil.specific_volume(np.asarray(p_a, dtype=float))
        x[3 * n : 4 * n] = volume_b / oil.specific_volume(np.asarray(p_b, dtype=float))
        return x

    def pressures(self, x: Vector | None = None) -> tuple[Vector, Vector]:
        """Chamber pressures ``(p_a, p_b)`` [Pa] gauge at state ``x`` (the current one by default)."""
        x = self.state if x is None else x
        y, _ = self.kinematics(x[: self.nv])
        return self._pressures_in(x, *self.volumes(y))

    def _pressures_in(self, x: Vector, volume_a: Vector, volume_b: Vector) -> tuple[Vector, Vector]:
        """``(p_a, p_b)`` [Pa] of the contents of ``x`` in the chambers' volumes (:mod:`.chamber`)."""
        n = self.nv
        return (
            self.oil.pressure(volume_a / x[2 * n : 3 * n]),
            self.oil.pressure(volume_b / x[3 * n : 4 * n]),
        )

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
        at rest on the bench, the valves centred. The torque command starts at the same value, the
        supply at :func:`~nnsmc_pin.plant.hydraulics.supply.start_pressure`, the ledger at zero.
        """
        q = np.asarray(q, dtype=float)
        if torque is None:
            torque = pin.computeGeneralizedGravity(self.model, self._data, q).copy()
        p_a, p_b = self.holding_pressures(q, torque)
        n = self.nv
        start = np.concatenate(
            (
                q,
                np.asarray(v, dtype=float),
                np.ones(2 * n),
                np.zeros(2 * n),
                [supply.start_pressure(self.supply)],
            )
        )
        self.state = self.with_pressures(start, p_a, p_b)
        self.tau_ref = np.array(torque, dtype=float)
        self.ledger = np.zeros(ledger_size(n))
        self._step = math.inf
        self.spool_memory = np.zeros(n)
        self.loop_command = np.zeros(n)
        self.loop_integral = np.zeros(n)
        self._sample = 0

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
        q, v, _, _, x_v, _, p_supply = self.split(x)
        fluid, arrays, oil = self.parameters.fluid, self.arrays, self.oil
        y, jacobian = self.kinematics(q)
        ydot = jacobian * v
        a_a, a_b = arrays.area_a, arrays.area_b
        volume_a, volume_b = self.volumes(y)
        p_a, p_b = self._pressures_in(x, volume_a, volume_b)
        stop = end_stop_force(
            y, ydot, arrays.stop_low, arrays.stop_high, arrays.stop_stiffness, arrays.stop_damping
        )
        seal = seal_friction_force(self.seal_friction, ydot, p_a, p_b)
        torque = jacobian * (a_a * p_a - a_b * p_b - seal + stop)  # eq. (5)
        if self.loop_rate > 0.0:  # the sampled loop's command, held between its samples
            command = self.loop_command.copy()
        else:
            command = self.inner_loop.command(tau_ref, jacobian, ydot, p_a, p_b, volume_a, volume_b)
        ps, pt = float(p_supply[0]), fluid.tank_pressure
        supply_a, a_tank, supply_b, b_tank = self.valve.edges(x_v, p_a, p_b, ps, pt)
        flow_a, flow_b = supply_a - a_tank, supply_b - b_tank
        leakage = arrays.leakage * (p_a - p_b)
        relief_a, relief_b = relief_flow(self.ports, p_a), relief_flow(self.ports, p_b)
        check_a, check_b = check_flow(self.ports, p_a, pt), check_flow(self.ports, p_b, pt)
        rate_a = flow_a - leakage - relief_a + check_a
        rate_b = flow_b + leakage - relief_b + check_b
        draw = supply_a + supply_b
        spec = self.supply
        if spec.pump:
            pump = spec.pump_flow
            vented = supply.relief_flow(spec, ps)
            supply_rate = (pump - vented - float(draw.sum())) / supply.capacitance(spec, oil, ps)
        else:
            pump, vented, supply_rate = float(draw.sum()), 0.0, 0.0
        # the ledger (balances.py): every element's oil, and the energy it dissipates or carries
        h_a, h_b = oil.enthalpy(p_a), oil.enthalpy(p_b)
        h_s, h_t = float(oil.enthalpy(np.array(ps))), float(oil.enthalpy(np.array(pt)))
        dead = arrays.dead_volume
        volume_rate_a = np.where(volume_a > 0.5 * dead, a_a * ydot, 0.0)
        volume_rate_b = np.where(volume_b > 0.5 * dead, -a_b * ydot, 0.0)
        valve_loss = (
            supply_a * (h_s - h_a) + a_tank * (h_a - h_t) + supply_b * (h_s - h_b) + b_tank * (h_b - h_t)
        )
        ledger_rate = np.concatenate(
            (
                flow_a,
                flow_b,
                leakage,
                relief_a,
                relief_b,
                check_a,
                check_b,
                draw,
                valve_loss,
                leakage * (h_a - h_b),
                relief_a * (h_a - h_t) + relief_b * (h_b - h_t),
                check_a * (h_t - h_a) + check_b * (h_t - h_b),
                p_a * volume_rate_a + p_b * volume_rate_b,
                [pump, vented, pump * (h_s - h_t), vented * (h_s - h_t)],
            )
        )
        return HydraulicTerms(
            y,
            ydot,
            jacobian,
            volume_a,
            volume_b,
            p_a,
            p_b,
            torque,
            jacobian * stop,
            command,
            flow_a,
            flow_b,
            leakage,
            rate_a,
            rate_b,
            np.array([supply_rate]),
            ledger_rate,
        )

    def rhs(self, x: Vector, tau_ref: Vector, sign: Vector | None = None) -> Vector:
        """``x'`` at state ``x`` under the held torque command ``tau_ref`` [N m]. Shape (6 n + 1,).

        ``sign`` holds the sign of the Coulomb friction (:meth:`Plant.accel`), for linearizations.
        """
        return self._rates(x, tau_ref, sign)[0]

    def _rates(self, x: Vector, tau_ref: Vector, sign: Vector | None = None) -> tuple[Vector, Vector]:
        """``(x', ledger')`` at state ``x``."""
        q, v, _, _, x_v, x_v_rate, _ = self.split(x)
        terms = self.terms(x, tau_ref)
        acceleration = self.accel(q, v, terms.torque, sign)
        target = self.valve.played(terms.command, self.spool_memory)
        spool = self.valve.spool_acceleration(target, x_v, x_v_rate)
        rate = np.concatenate(
            (
                v,
                acceleration,
                terms.content_a_rate,
                terms.content_b_rate,
                x_v_rate,
                spool,
                terms.supply_rate,
            )
        )
        return rate, terms.ledger_rate

    def pressure_rates(self, x: Vector, tau_ref: Vector) -> tuple[Vector, Vector]:
        """``(p_a', p_b')`` [Pa/s] at state ``x``: ``beta_e / V (c' sigma - V')`` (0 in vapour)."""
        terms = self.terms(x, tau_ref)
        oil, arrays = self.oil, self.arrays
        rates = []
        for p, volume, content_rate, volume_rate in (
            (terms.p_a, terms.volume_a, terms.content_a_rate, arrays.area_a * terms.ydot),
            (terms.p_b, terms.volume_b, terms.content_b_rate, -arrays.area_b * terms.ydot),
        ):
            sigma = oil.specific_volume(p)
            rate = oil.bulk_modulus_at(p) / volume * (content_rate * sigma - volume_rate)
            rates.append(np.where(p > oil.vapour_pressure, rate, 0.0))
        return rates[0], rates[1]

    # -- the sampled loop's control period (the interface of Plant) --------------------------------

    def start(self, q: Vector, v: Vector) -> None:
        """Begin a sampled run at ``(q, v)``: the chambers hold ``G(q)``, the valves centred."""
        self.reset(q, v)

    def substeps_for(self, dt: float, requested: int) -> int:
        """The parameters' fixed RK4 ``substeps``, else 1 (the error-controlled steps choose).

        ``requested`` (the torque-source plant's setting) does not apply to the bench. Without
        fixed substeps, the bench is probed at the current state (the run's start) and its
        :func:`probe_states`: a fastest mode that needs more than :data:`MAX_STEPS` steps per
        period for the explicit method's stability alone refuses the run before it starts.

        Raises:
            StepTooStiffError: That refusal; the message names the bench's stiffness parameters,
                their values and the steps they need.
        """
        self.loop_samples(dt)
        if self.parameters.substeps is not None:
            return self.parameters.substeps
        fastest = fastest_mode(self, [self.state])
        steps = math.ceil(dt * fastest / DP5_STABILITY_LIMIT)
        if steps > MAX_STEPS:
            raise StepTooStiffError(
                f"The hydraulic bench at {self.stiffness_settings()} needs {steps} steps per "
                f"{dt:g} s control period ({substeps_reason(fastest)}), more than the "
                f"{MAX_STEPS} it may take. {SUBSTEPS_FIX}",
                steps,
                MAX_STEPS,
                fastest,
                dt,
            )
        return 1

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
        if self.loop_rate > 0.0:
            self._sample_loop(self.state)
            return self.terms(self.state, self.tau_ref).torque
        terms = self.terms(self.state, self.tau_ref)
        self.spool_memory = self.valve.played(terms.command, self.spool_memory)
        return terms.torque

    @property
    def loop_rate(self) -> float:
        """The torque loop's sampling rate [Hz]; 0 for a continuous one.

        Also 0 for a loop a user replaced with one that has no ``rate``.
        """
        return float(getattr(self.inner_loop, "rate", 0.0))

    def loop_samples(self, dt: float) -> int:
        """The sampled torque loop's samples per control period ``dt`` [s] (1 when continuous).

        Raises:
            ConfigurationError: Its rate is not a whole multiple of the control rate.
        """
        rate = self.loop_rate
        if rate == 0.0:
            return 1
        samples = round(rate * dt)
        if samples < 1 or abs(samples - rate * dt) > 1e-9 * samples:
            raise ConfigurationError(
                f"[inner_loop] rate = {rate:g} Hz must be a whole multiple of the control rate "
                f"{1.0 / dt:g} Hz (dt = {dt:g} s); use e.g. rate = {max(1, samples) / dt:g}."
            )
        return samples

    def restore_loop(self, values: Vector) -> None:
        """Take a kernel run's final sampled-loop state, as a Python run leaves it.

        Its ``plant_loop``: the loop's command and integral, its sample count and the carried step.
        """
        n = self.nv
        self.loop_command, self.loop_integral = values[:n].copy(), values[n : 2 * n].copy()
        self._sample, self._step = int(values[2 * n]), float(values[2 * n + 1])

    def _sample_loop(self, x: Vector) -> None:
        """One sample of the digital torque loop at state ``x`` (:mod:`.inner_loop`).

        Noisy pressures in, a held command out; the PI's integral and the valves' play memory move.
        """
        n, loop = self.nv, self.inner_loop
        q, v = x[:n], x[n : 2 * n]
        y, jacobian = self.kinematics(q)
        volume_a, volume_b = self.volumes(y)
        p_a, p_b = self._pressures_in(x, volume_a, volume_b)
        if loop.pressure_noise > 0.0:
            noise_a, noise_b = pressure_noise(loop.noise_seed, self._sample, n, loop.pressure_noise)
            p_a, p_b = p_a + noise_a, p_b + noise_b
        tau = self.tau_ref
        ydot = jacobian * v
        self.loop_command = loop.command(
            tau, jacobian, ydot, p_a, p_b, volume_a, volume_b, self.loop_integral
        )
        if loop.integral_time > 0.0:
            period = 1.0 / loop.rate
            error = loop.force_error(tau, jacobian, p_a, p_b)
            self.loop_integral = self.loop_integral + (period / loop.integral_time) * error
        self.spool_memory = self.valve.played(self.loop_command, self.spool_memory)
        self._sample += 1

    def advance(self, t: float, q: Vector, v: Vector, dt: float, substeps: int) -> tuple[Vector, Vector]:
        """Advance ``dt`` [s] under the held command; the new ``(q, v)``.

        ``(q, v)`` are the joint part of the state (the ones the last period returned); the
        contents, spools and supply are the plant's own, and the ledger integrates with them. With
        fixed ``[hydraulics] substeps``, ``substeps`` RK4 steps; otherwise error-controlled
        Dormand-Prince steps (the module docstring), ``substeps`` unused. A sampled torque loop
        splits the period at its samples and holds its command over each (per sample, then,
        ``substeps`` RK4 steps).

        Raises:
            StepTooStiffError: A period needs more than :data:`MAX_STEPS` steps.
        """
        n, m = self.nv, self.state.size
        z = np.concatenate((self.state, self.ledger))
        z[:n], z[n : 2 * n] = q, v
        tau_ref = self.tau_ref

        def rate(z: Vector) -> Vector:  # the command is held over the period
            return np.concatenate(self._rates(z[:m], tau_ref))

        samples = self.loop_samples(dt)
        interval = dt / samples
        steps = 0  # over the whole period, its loop samples included
        for sample in range(samples):
            if sample > 0:  # the first sample was the hold's
                self._sample_loop(z[:m])
            if self.parameters.substeps is not None:
                h = interval / substeps
                for _ in range(substeps):
                    k1 = rate(z)
                    k2 = rate(z + 0.5 * h * k1)
                    k3 = rate(z + 0.5 * h * k2)
                    k4 = rate(z + h * k3)
                    z = z + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            else:
                z, steps = self._error_controlled(rate, z, m, interval, dt, steps)
        self.state, self.ledger = z[:m].copy(), z[m:].copy()
        return z[:n].copy(), z[n : 2 * n].copy()

    def _error_controlled(  # type: ignore[no-untyped-def]
        self, rate, z: Vector, m: int, dt: float, period: float, steps: int
    ) -> tuple[Vector, int]:
        """Dormand-Prince 5(4) steps over ``dt``; the error norm over the state's ``m`` entries.

        ``period`` is the control period, ``steps`` those its earlier loop samples took; returns
        the new ``z`` and the period's steps so far.
        """
        atol = self._atol()
        t, h = 0.0, min(self._step, dt)
        k = [rate(z)]
        rejections = 0
        while t < dt:
            last = t + h >= dt * (1.0 - 1e-12)
            if last:
                h = dt - t
            del k[1:]
            for row in DP45_A[:5]:
                k.append(rate(z + h * _weighted(row, k)))
            new = z + h * _weighted(DP45_B, k)
            k.append(rate(new))
            error = h * _weighted(DP45_E, k)
            scale = atol + STEP_RTOL * np.maximum(np.abs(z[:m]), np.abs(new[:m]))
            squares = 0.0
            for ratio in (error[:m] / scale).tolist():  # summed in order, as the kernel does
                squares += ratio * ratio
            norm = math.sqrt(squares / m)
            steps += 1
            if steps > MAX_STEPS:
                raise self.too_many_steps(h, norm, period)
            if norm <= 1.0:  # NaN is rejected
                factor = (
                    _MAX_FACTOR
                    if norm == 0.0
                    else min(_MAX_FACTOR, max(_MIN_FACTOR, _SAFETY * norm**-0.2))
                )
                if rejections:
                    factor = min(factor, 1.0)
                t = dt if last else t + h
                z = new
                k = [k[6]]
                self._step = min(h * factor, dt)
                h, rejections = self._step, 0
            else:
                h *= max(_MIN_FACTOR, _SAFETY * norm**-0.2) if math.isfinite(norm) else _MIN_FACTOR
                rejections += 1
        return z, steps

    def too_many_steps(self, h: float, norm: float, dt: float) -> StepTooStiffError:
        """The refusal of a control period that took more than :data:`MAX_STEPS` steps."""
        return StepTooStiffError(
            f"The hydraulic bench at {self.stiffness_settings()} took more than {MAX_STEPS} "
            f"steps in one {dt:g} s control period (the last {h:.3g} s long, error norm "
            f"{norm:.3g}). {SUBSTEPS_FIX}",
            MAX_STEPS + 1,
            MAX_STEPS,
            math.nan,
            dt,
        )

    def _atol(self) -> Vector:
        """:data:`STEP_ATOL` per state entry, shape (6 n + 1,)."""
        n = self.nv
        return np.repeat(np.array(STEP_ATOL), [n, n, 2 * n, n, n, 1])

    def signals(self) -> dict[str, Vector]:
        """The hydraulic signals of the current state, for the run's log (:data:`SIGNALS`).

        Each shape (n,): ``p_a, p_b`` [Pa], ``spool`` [-] (``x_v``), ``valve_command`` [-] (``u``,
        unsaturated), ``stop_torque`` [N m], ``valve_saturated`` (1 where ``|u| >= 1``), the
        contents ``content_a, content_b`` [m^3] and the ledger's ``oil_*`` [m^3] and ``energy_*``
        [J] (:mod:`.balances`); ``supply`` shape (5,).
        """
        x, n = self.state, self.nv
        _, _, c_a, c_b, x_v, _, p_supply = self.split(x)
        terms = self.terms(x, self.tau_ref)
        values = (
            terms.p_a,
            terms.p_b,
            x_v.copy(),
            terms.command,
            terms.stop_torque,
            (np.abs(terms.command) >= 1.0).astype(float),
            c_a.copy(),
            c_b.copy(),
        )
        signals = dict(zip(SIGNALS[:8], values, strict=True))
        signals.update(ledger_signals(self.ledger, n))
        signals["supply"] = np.concatenate((p_supply, self.ledger[-4:]))
        return signals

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

    def logged_state(self, result: SimulationLog, row: int) -> Vector:
        """The state of a run's logged sample ``row``, as far as its log holds it.

        The spools' velocities, which nothing logged needs, are zero.
        """
        signals = result.signals
        return np.concatenate(
            (
                result.q[row],
                result.v[row],
                signals["content_a"][row],
                signals["content_b"][row],
                signals["spool"][row],
                np.zeros(self.nv),
                signals["supply"][row, :1],
            )
        )

    def stored_energy(self, x: Vector | None = None) -> float:
        """Energy [J] stored in the oil and the accumulator's gas at state ``x`` (the current one).

        The chambers', the supply's oil and the gas, gauge and relative to the tank (:mod:`.chamber`).
        """
        x = self.state if x is None else x
        n, oil, pt = self.nv, self.oil, self.parameters.fluid.tank_pressure
        y, _ = self.kinematics(x[:n])
        volume_a, volume_b = self.volumes(y)
        chambers = oil.stored_energy(x[2 * n : 3 * n], volume_a, pt).sum()
        chambers += oil.stored_energy(x[3 * n : 4 * n], volume_b, pt).sum()
        p_s, spec = float(x[6 * n]), self.supply
        if not spec.pump:
            return float(chambers)
        node = supply.content(spec, oil, p_s) * (
            float(oil.energy(np.array(p_s))) - float(oil.enthalpy(np.array(pt)))
        )
        return float(chambers + node + supply.gas_energy(spec, p_s))

    # -- frequencies and step --------------------------------------------------------------------

    def natural_frequencies(self, q: Vector) -> Vector:
        """Hydraulic natural frequency of each actuator at ``q`` [rad/s], the others held.

        ``omega_h = sqrt((beta_a A_a^2 / V_a + beta_b A_b^2 / V_b) J^2 / M_ii(q))`` (Merritt 1967:
        the chambers' oil springs on the joint's own inertia; ``4 beta A^2 / V_t`` for a symmetric
        actuator at mid stroke), with the chambers holding ``G(q)`` (:meth:`chamber_stiffness`).
        Shape (n,).
        """
        q = np.asarray(q, dtype=float)
        stiffness = self.chamber_stiffness(q)
        inertia = np.diag(pin.crba(self.model, self._data, q)).copy()
        return np.sqrt(stiffness / inertia)

    def chamber_stiffness(self, q: Vector) -> Vector:
        """Joint stiffness of the closed chambers [N m/rad], ``(b_a A_a^2/V_a + b_b A_b^2/V_b) J^2``.

        ``b_a, b_b`` are the effective bulk moduli (:mod:`.chamber`) at the pressures that
        hold the gravity torque ``G(q)`` (:meth:`holding_pressures`).
        """
        q = np.asarray(q, dtype=float)
        y, jacobian = self.kinematics(q)
        volume_a, volume_b = self.volumes(y)
        gravity = pin.computeGeneralizedGravity(self.model, self._data, q).copy()
        p_a, p_b = self.holding_pressures(q, gravity)
        a_a, a_b, oil = self.arrays.area_a, self.arrays.area_b, self.oil
        linear = (
            oil.bulk_modulus_at(p_a) * a_a**2 / volume_a + oil.bulk_modulus_at(p_b) * a_b**2 / volume_b
        )
        return linear * jacobian**2

    def jacobian_matrix(self, x: Vector, tau_ref: Vector) -> Vector:
        """``d rhs / d x`` by central differences, scaled per state. Shape (6 n + 1, 6 n + 1).

        The Coulomb friction's sign is held at ``sign(v)``: its jump at ``v = 0`` has no slope.
        """
        n = x.size
        sign = np.sign(x[self.nv : 2 * self.nv])
        scale = np.concatenate(
            (np.full(2 * self.nv, 1e-6), np.full(2 * self.nv, 1e-13), np.full(2 * self.nv, 1e-6), [1e2])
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
        oil = self.oil
        substeps = self.parameters.substeps
        return HydraulicSpec(
            fluid=FluidSpec(
                supply_pressure=fluid.supply_pressure,
                tank_pressure=fluid.tank_pressure,
                bulk_modulus=oil.bulk_modulus,
                air_fraction=oil.air_fraction,
                vapour_pressure=oil.vapour_pressure,
            ),
            valve=kernel_spec_of(self.valve, "the hydraulic plant's"),
            inner_loop=kernel_spec_of(loop, "the hydraulic plant's"),
            cylinder=kernel_spec_of(cylinders[0], "the hydraulic plant's") if cylinders else None,
            arrays=arrays,
            seal_friction=self.seal_friction,
            ports=self.ports,
            supply=self.supply,
            stepping=StepSpec(
                substeps=0 if substeps is None else substeps,
                rtol=STEP_RTOL,
                atol=self._atol(),
                max_steps=MAX_STEPS,
            ),
            initial_state=self.state,
        )


SUBSTEPS_FIX = (
    "Lower the setting that was raised, or set [hydraulics] substeps to a fixed RK4 step count to "
    "run it anyway (slowly, and without error control: the bench's stiffest modes want an "
    "implicit method)."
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


def substeps_reason(fastest: float) -> str:
    """Why a refusal's count: the fastest mode and the stability bound, in words."""
    return (
        f"its fastest mode, |lambda| = {fastest:.3g} 1/s, at the Dormand-Prince stability bound "
        f"h |lambda| <= {DP5_STABILITY_LIMIT}"
    )


def choose_substeps(plant: HydraulicPlant, states: list[Vector], dt: float) -> int:
    """Fixed RK4 substeps per period ``dt`` [s] with ``h |lambda|_max <= 0.5`` (:func:`fastest_mode`).

    A count for ``[hydraulics] substeps``, from the probe's modes only (the module docstring).
    """
    return max(1, math.ceil(dt * fastest_mode(plant, states) / STEP_ACCURACY))


def _weighted(weights: Vector, stages: list[Vector]) -> Vector:
    """``sum_j w_j k_j`` over the stages, in stage order (the kernel's order), zero weights skipped."""
    total = weights[0] * stages[0]
    for w, stage in zip(weights[1:], stages[1:]):
        if w != 0.0:
            total = total + w * stage
    return total
