"""Closed-loop simulation of a controller on the true plant.

``dt`` is the control period in both modes: the period at which the controller samples, adapts
its weights (:meth:`Controller.update`, whose learning rates are per sample) and is logged. The
two modes differ in how the control law meets the plant:

* ``"sampled"``: a digital controller. At each sample ``k`` the simulator reads the state
  (through the measurement model, if any), computes ``tau_k = torque(...)``, runs one adaptation
  step ``update(...)`` (unless frozen), and holds ``tau_k`` (zero-order hold) while ``substeps``
  RK4 steps of ``dt / substeps`` advance the plant.
* ``"continuous"``: a hybrid system, like a Simulink model with a continuous plant and control
  law and a discrete adaptation block. The control law ``torque(t, q, v, q_d(t))`` is part of
  the ODE and is evaluated at every stage of the integrator (:mod:`.integrators`: adaptive
  Dormand-Prince 5(4) by default, or fixed-step RK4), with the weights held over each control
  interval ``[t_k, t_k + dt]``. At each control instant ``t_k`` the simulator logs the state
  and ``tau_k = torque(t_k, ...)``, integrates the interval, then runs one ``update(t_k, ...)``
  with the state and torque at ``t_k``; the new weights act from ``t_{k+1}`` on, as in sampled
  mode. The measurement model is not available in this mode.

The near-singular inertia. With the point-mass model, ``M_11 = m2 (l2 s2)^2 + m3 (l2 s2 + l3
s23)^2`` falls to 5.5e-4 kg m^2 when the arm is vertical, at t = 0, 10, 20 and 30 s on trajectory
(44). The ``-K s`` term of eq. (14) then puts a pole at ``-K_1 / M_11 = -2.3e4 1/s`` on joint 1. A
loop sampled at ``Ts`` multiplies ``s_1`` by about ``1 - K_1 Ts / M_11`` per sample, which is
unstable once ``M_11 < K_1 Ts / 2`` (6.3e-3 kg m^2 at 1 kHz). Measured on paper-sim with eq. (14)
and Table 2 gains at 1 kHz: ``s_1`` grows by a factor -21 to -22 per sample from a 4e-6 seed
(Coulomb friction), and ``|qdot_1|`` passes 100 rad/s at t = 8 ms; 0.5, 0.2 and 0.1 ms diverge
too, 50 us is stable. This is a real property of a digital controller at that rate on this model,
not an integration artefact; the paper's Simulink simulation is continuous. The bundled
``paper-sim`` scenario therefore runs in continuous mode. There the stiff pole only limits the
integration step: Dormand-Prince's error control shortens its steps to about
``3.3 M_11 / K_1`` (1.4e-4 s) near the vertical pose by itself, and takes about one step per
control period elsewhere. Fixed-step RK4 needs ``step K / M_11 < 2.785`` everywhere (1.2e-4 s
for K = 12.5; PD with gravity compensation takes the arm closer to vertical, M_11 = 2.6e-4 kg
m^2 near t = 9.7 s, and needs 50 us).

Divergence. After every block of logged samples the simulator checks that positions, velocities
and torques are finite and within :class:`DivergenceLimits`; the first logged sample outside them
raises :class:`SimulationDivergedError` with its time, joint and values. In continuous mode the
adaptive integrator also raises it when its step would fall below ``min_step``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError
from nnsmc_pin.model.robot import RobotModel, load_robot
from nnsmc_pin.simulation.integrators import Integrator, integrator_from_table, rk4_step
from nnsmc_pin.simulation.measurement import MeasurementModel, measurement_from_table
from nnsmc_pin.simulation.plant import JointFriction, Plant
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.scenario import SIMULATION_MODES, Scenario
from nnsmc_pin.trajectory import ReferenceSample, SinusoidalReference, reference_table
from nnsmc_pin.validation import finite_array, positive_time, whole_multiple

Vector = NDArray[np.float64]

_CHECK_BLOCK = 64
"""Logged samples between two divergence checks."""


@dataclass(frozen=True)
class DivergenceLimits:
    """Bounds beyond which a run counts as diverged. Non-finite values always do.

    The defaults are far beyond any motion of the tracking tasks (reference speeds below 1 rad/s,
    torques below 100 N m for the paper's arm) yet tight enough to catch a transient numerical
    blow-up that recovers by itself: PD with gravity compensation in continuous mode with a
    fixed RK4 step of 1e-4 s spins joint 1 up to 665 rad/s and 6.6e3 N m near t = 9.7 s, then
    settles.

    Attributes:
        position: Largest admissible ``|q_i|`` [rad] (about 16 turns).
        velocity: Largest admissible ``|qdot_i|`` [rad/s] (about 950 rpm).
        torque: Largest admissible ``|tau_i|`` [N m].
    """

    position: float = 100.0
    velocity: float = 100.0
    torque: float = 1.0e4

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "torque"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value > 0.0):
                raise ConfigurationError(f"DivergenceLimits.{name} must be > 0, got {value!r}.")


def build_plant(
    scenario: Scenario,
    robot: RobotModel,
    payload_offset: ArrayLike = (0.0, 0.0, 0.0),
    payload_frame: str | None = None,
) -> Plant:
    """The true plant of a scenario: ``robot`` plus the scenario's payload schedule and friction.

    Args:
        scenario: Provides the payload schedule and the friction coefficients.
        robot: The URDF model (without payload), e.g. from :func:`nnsmc_pin.load_robot`.
        payload_offset: Point-mass position in the payload frame [m]. Shape (3,).
        payload_frame: Frame carrying the payload; the end effector by default.

    Raises:
        ConfigurationError: The scenario's friction does not have one entry per joint.
    """
    if scenario.viscous_friction.shape != (robot.nv,):
        raise ConfigurationError(
            f"Scenario {scenario.name!r} gives friction for {scenario.viscous_friction.shape[0]} "
            f"joints, but robot {robot.name!r} has {robot.nv}."
        )
    friction = JointFriction(scenario.viscous_friction, scenario.coulomb_friction)
    return Plant(robot, scenario.payload, friction, payload_offset, payload_frame)


DIVERGENCE_HINT = (
    "A sampled loop with a large gain on a small inertia is unstable when gain * dt / M_ii > 2: "
    "reduce dt, use mode='continuous' (the control law inside the integrator), or lower the gains."
)
"""How to fix a loop whose state or torque left its bounds; ends the divergence message."""


class RunTiming(NamedTuple):
    """The resolved mode and clock of a run; arguments left at None take the scenario's value."""

    mode: str
    dt: float
    """Control period [s]."""
    duration: float
    """Simulated time [s]."""
    steps: int
    """Control periods in the run."""
    log_period: float
    """Spacing of the logged samples [s]."""
    every: int
    """Control periods per logged sample."""
    substeps: int
    """RK4 steps per control period in sampled mode."""


def run_timing(
    scenario: Scenario,
    mode: str | None = None,
    dt: float | None = None,
    duration: float | None = None,
    log_period: float | None = None,
    substeps: int | None = None,
) -> RunTiming:
    """Resolve and check a run's mode, periods and counts against its scenario.

    Raises:
        ConfigurationError: An unknown mode, a non-positive time, a duration or log period that is
            not a whole multiple of ``dt``, or ``substeps`` not an integer >= 1.
    """
    mode = scenario.mode if mode is None else mode
    if mode not in SIMULATION_MODES:
        raise ConfigurationError(f"mode must be one of {list(SIMULATION_MODES)}, got {mode!r}.")
    dt = positive_time(scenario.dt if dt is None else dt, "dt")
    duration = positive_time(scenario.duration if duration is None else duration, "duration")
    steps = whole_multiple(duration, dt, "duration", "dt")
    if log_period is None:
        log_period = dt if scenario.log_period is None else scenario.log_period
    period = positive_time(log_period, "log_period")
    every = whole_multiple(period, dt, "log_period", "dt")
    substeps = scenario.substeps if substeps is None else substeps
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ConfigurationError(f"substeps must be an integer >= 1, got {substeps!r}.")
    return RunTiming(mode, dt, duration, steps, period, every, substeps)


def simulate(
    scenario: Scenario,
    controller: Controller,
    *,
    plant: Plant | None = None,
    mode: str | None = None,
    dt: float | None = None,
    duration: float | None = None,
    substeps: int | None = None,
    integrator: Integrator | None = None,
    log_period: float | None = None,
    measurement: MeasurementModel | bool | None = None,
    freeze_adaptation: bool = False,
    reset: bool = True,
    q0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    limits: DivergenceLimits | None = None,
    progress: Callable[[float], None] | None = None,
) -> SimulationResult:
    """Run ``controller`` on the true plant of ``scenario``.

    Arguments left at None take the scenario's value.

    Args:
        scenario: Reference, payload, friction, duration and the default mode, control period
            and integrator.
        controller: The controller, built with ``dt`` equal to the run's control period. Its
            nominal model is its own business; the plant does not use it.
        plant: The true plant; by default :func:`build_plant` of the scenario's robot.
        mode: ``"sampled"`` or ``"continuous"``, see the module docstring.
        dt: Control period [s]: sampling, adaptation and (by default) logging period.
        duration: Simulated time [s], a whole multiple of ``dt``.
        substeps: RK4 steps per control period in sampled mode, >= 1.
        integrator: Continuous-mode integrator, e.g. ``DormandPrince45(rtol=1e-8)`` or
            ``FixedStepRK4(5e-5)``; by default built from the scenario's ``[integrator]`` table.
            It is reset before the run, and its ``stats`` count the steps taken afterwards.
        log_period: Spacing of the recorded samples [s], an integer multiple of ``dt``.
        measurement: Encoder model; None uses the scenario's ``[measurement]`` table if it has
            one, False forces the true state.
        freeze_adaptation: Skip ``controller.update``, so adapted weights keep their values.
        reset: Call ``controller.reset()`` before the run.
        q0: Initial joint positions [rad]; ``q_d(0)`` by default. Shape (nv,).
        v0: Initial joint velocities [rad/s]; ``qdot_d(0)`` by default. Shape (nv,).
        limits: Divergence bounds; :class:`DivergenceLimits` defaults when None.
        progress: Called with the completed fraction in [0, 1] about every 1 % of the run.

    Returns:
        The logged run, one row per ``log_period`` at the control instants.

    Raises:
        ConfigurationError: Bad mode, period, duration, integrator, or a controller built for
            another ``dt``.
        SimulationDivergedError: A state or torque became non-finite or left ``limits``, or the
            adaptive integrator could not meet its tolerance above its minimum step.
    """
    mode, dt, duration, steps, period, every, substeps = run_timing(
        scenario, mode, dt, duration, log_period, substeps
    )
    if not math.isclose(controller.dt, dt, rel_tol=1e-9):
        raise ConfigurationError(
            f"Controller {type(controller).__name__} was built with dt={controller.dt} s but the "
            f"simulation's control period is dt={dt} s (mode {mode!r}); build it with dt={dt}."
        )
    model = _measurement(scenario, measurement)
    if model is not None and mode == "continuous":
        raise ConfigurationError(
            "The measurement model samples the encoders at the control period; use "
            "mode='sampled', or measurement=False for a continuous run."
        )
    if mode == "continuous":
        if integrator is None:
            integrator = integrator_from_table(scenario.integrator or {})
        integrator.check_period(dt)
        integrator.reset()
    plant = plant if plant is not None else build_plant(scenario, load_robot(scenario.robot))
    nv = plant.nv
    if scenario.reference.dof != nv:
        raise ConfigurationError(
            f"Scenario {scenario.name!r} has a {scenario.reference.dof}-joint reference but the "
            f"plant has {nv} joints."
        )
    limits = limits or DivergenceLimits()
    if reset:
        controller.reset()

    # The reference at the control instants; continuous mode samples it between them as well.
    q_table, v_table, a_table = reference_table(scenario.reference, np.arange(steps) * dt)
    ref0 = ReferenceSample(q_table[0], v_table[0], a_table[0])
    q = ref0.q.copy() if q0 is None else finite_array(q0, "q0", (nv,)).copy()
    v = ref0.v.copy() if v0 is None else finite_array(v0, "v0", (nv,)).copy()

    rows = (steps + every - 1) // every
    log = _Log(rows, nv, model is not None)
    # A payload switch takes effect at the first control instant at or after its time.
    switch_steps = [math.ceil(t / dt - 1e-9) for t in plant.payload.times] + [steps + 1]
    level_of_row = np.searchsorted(switch_steps, np.arange(rows) * every, side="right") - 1
    adapt = not freeze_adaptation
    torque, update = controller.torque, controller.update
    accel_plant = plant.accel
    report = max(1, steps // 100)
    level = 0

    with np.errstate(over="ignore", invalid="ignore"):
        if mode == "sampled":
            h = dt / substeps
            sensor = model.sensor(dt, nv) if model is not None else None
            tau = np.zeros(nv)

            def held(t: float, q: Vector, v: Vector) -> Vector:
                return accel_plant(level, q, v, tau)

            for k in range(steps):
                t = k * dt
                ref = ReferenceSample(q_table[k], v_table[k], a_table[k])
                if sensor is None:
                    q_read, v_read = q, v
                else:
                    q_read, v_read = sensor.measure(q)
                tau = torque(t, q_read, v_read, ref)
                if adapt:
                    update(t, q_read, v_read, ref, tau)
                if k % every == 0:
                    row = k // every
                    log.record(row, q, v, tau, controller.adapted_gains(), q_read, v_read)
                    if row % _CHECK_BLOCK == _CHECK_BLOCK - 1:
                        log.check(row, limits, plant, every * dt)
                while k >= switch_steps[level + 1]:
                    level += 1
                for i in range(substeps):
                    q, v = rk4_step(held, t + i * h, q, v, h)
                if progress is not None and k % report == 0:
                    progress(k / steps)
        else:
            assert integrator is not None
            reference = _stage_reference(scenario.reference)
            advance = integrator.advance

            def closed_loop(t: float, q: Vector, v: Vector) -> Vector:
                return accel_plant(level, q, v, torque(t, q, v, reference(t)))

            for k in range(steps):
                t = k * dt
                ref = ReferenceSample(q_table[k], v_table[k], a_table[k])
                while k >= switch_steps[level + 1]:
                    level += 1
                tau = torque(t, q, v, ref)
                if k % every == 0:
                    row = k // every
                    log.record(row, q, v, tau, controller.adapted_gains(), q, v)
                    if row % _CHECK_BLOCK == _CHECK_BLOCK - 1:
                        log.check(row, limits, plant, every * dt)
                try:
                    q_next, v_next = advance(
                        closed_loop, t, (k + 1) * dt, q, v, accel_plant(level, q, v, tau)
                    )
                except SimulationDivergedError:
                    # A non-finite or out-of-bounds logged sample is the clearer report.
                    if k % every == 0:
                        log.check(k // every, limits, plant, every * dt)
                    raise
                if adapt:
                    update(t, q, v, ref, tau)
                q, v = q_next, v_next
                if progress is not None and k % report == 0:
                    progress(k / steps)
    log.check(rows - 1, limits, plant, every * dt)
    if progress is not None:
        progress(1.0)
    ref_rows = np.arange(rows) * every
    return SimulationResult(
        t=cast("NDArray[np.float64]", ref_rows * dt),
        q=log.q,
        v=log.v,
        q_ref=q_table[ref_rows],
        v_ref=v_table[ref_rows],
        tau=log.tau,
        payload_mass=plant.payload.masses[level_of_row],
        gains=log.gains,
        controller=getattr(controller, "name", type(controller).__name__),
        scenario=scenario.name,
        dt=dt,
        mode=mode,
        log_period=every * dt,
        q_measured=log.q_read,
        v_measured=log.v_read,
    )


class _Log:
    """Preallocated histories, filled row by row."""

    def __init__(self, rows: int, nv: int, measured: bool):
        self.q = np.empty((rows, nv))
        self.v = np.empty((rows, nv))
        self.tau = np.empty((rows, nv))
        self.q_read = np.empty((rows, nv)) if measured else None
        self.v_read = np.empty((rows, nv)) if measured else None
        self.gains: dict[str, Vector] = {}
        self.checked = 0

    def record(
        self,
        row: int,
        q: Vector,
        v: Vector,
        tau: Vector,
        gains: dict[str, Vector],
        q_read: Vector,
        v_read: Vector,
    ) -> None:
        self.q[row] = q
        self.v[row] = v
        self.tau[row] = tau
        if self.q_read is not None and self.v_read is not None:
            self.q_read[row] = q_read
            self.v_read[row] = v_read
        for name, value in gains.items():
            history = self.gains.get(name)
            if history is None:
                history = self.gains[name] = np.full((self.q.shape[0],) + np.shape(value), np.nan)
            history[row] = value

    def check(self, row: int, limits: DivergenceLimits, plant: Plant, period: float) -> None:
        """Raise if a sample in rows ``checked .. row`` is non-finite or out of bounds."""
        lo, hi = self.checked, row + 1
        self.checked = hi
        blocks = (
            ("q", self.q, limits.position, "rad"),
            ("qdot", self.v, limits.velocity, "rad/s"),
            ("tau", self.tau, limits.torque, "N m"),
        )
        bad = np.zeros(hi - lo, dtype=bool)
        for _, values, bound, _ in blocks:
            bad |= ~np.all(np.abs(values[lo:hi]) <= bound, axis=1)  # NaN fails the comparison
        if not bad.any():
            return
        first = lo + int(np.argmax(bad))
        for label, values, bound, unit in blocks:
            joints = np.flatnonzero(~(np.abs(values[first]) <= bound))
            if joints.size:
                joint = int(joints[0])
                name = plant.robot.joint_names[joint]
                t = first * period
                raise SimulationDivergedError(
                    f"Simulation diverged at t = {t:.6g} s in joint {joint + 1} ({name}): "
                    f"{label} = {values[first, joint]:.6g} {unit} exceeds the bound {bound:g} "
                    f"{unit} (or is not finite). State at that sample: q = {self.q[first]}, "
                    f"qdot = {self.v[first]}, tau = {self.tau[first]}. {DIVERGENCE_HINT}",
                    time=t,
                    joint=joint,
                    signal=label,
                )


def _measurement(
    scenario: Scenario, measurement: MeasurementModel | bool | None
) -> MeasurementModel | None:
    if measurement is None:
        table = scenario.measurement
        return None if table is None else measurement_from_table(table)
    if measurement is False:
        return None
    if isinstance(measurement, MeasurementModel):
        return measurement
    raise ConfigurationError(
        f"measurement must be a MeasurementModel, False or None, got {measurement!r}."
    )


def _stage_reference(
    reference: Callable[[float], ReferenceSample],
) -> Callable[[float], ReferenceSample]:
    """``t -> ReferenceSample`` for the integrator stages: the sinusoid's own fast path if it has one."""
    if isinstance(reference, SinusoidalReference):
        return reference.sampler()
    return reference
