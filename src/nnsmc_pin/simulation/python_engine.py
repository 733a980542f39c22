"""The Python engine: the closed loop of a controller on the true plant, the reference loop.

``dt`` is the control period in both modes: the period at which the controller samples, adapts
its weights (:meth:`Controller.update`, whose learning rates are per sample) and is logged. The
two modes differ in how the control law meets the plant:

* ``"sampled"``: a digital controller. At each sample ``k`` the simulator reads the state
  (through the measurement model, if any), computes ``tau_k = torque(...)``, runs one adaptation
  step ``update(...)`` (unless frozen, or the state read or ``tau_k`` is not finite), both through
  the controller step (:mod:`nnsmc_pin.controllers.controller_step`, the period's order), and
  holds ``tau_k`` (zero-order hold) while ``substeps`` RK4 steps of ``dt / substeps`` advance
  the plant. The plant's :meth:`~nnsmc_pin.plant.Plant.hold` and
  :meth:`~nnsmc_pin.plant.Plant.advance` make one loop serve both plants: the torque sources apply the
  actuator limits and hold the torque, the hydraulic bench holds the torque as its inner loops'
  command and integrates its pressures and spools as well.
* ``"continuous"``: a hybrid system, like a Simulink model with a continuous plant and control
  law and a discrete adaptation block. The control law ``torque(t, q, v, q_d(t))`` is part of
  the ODE and is evaluated at every stage of the integrator (:mod:`.integrators`: adaptive
  Dormand-Prince 5(4) by default, or fixed-step RK4; :mod:`.rosenbrock`: the stiff-aware ROS2),
  with the weights held over each control
  interval ``[t_k, t_k + dt]``. At each control instant ``t_k`` the simulator logs the state
  and ``tau_k = torque(t_k, ...)``, integrates the interval, then runs one ``update(t_k, ...)``
  with the state and torque at ``t_k``; the new weights act from ``t_{k+1}`` on, as in sampled
  mode. The measurement model is not available in this mode. The closed loop jumps at ``t_k``
  where the payload changes or a spline reference has a break, and at every instant for a
  controller that adapts
  (:attr:`~nnsmc_pin.controllers.base.Controller.torque_jumps`, unless frozen); the integrator
  restarts there (:meth:`~nnsmc_pin.plant.integrators.Integrator.restarts`), and, as
  Dormand-Prince with ``restart="at_jumps"``, may step across the other instants and read the
  state there from its dense output.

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

import sys
from collections.abc import Callable

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from nnsmc_pin.controllers.controller_step import ControllerStep, SafeCommand
from nnsmc_pin.controllers.step_guards import InputGuards
from nnsmc_pin.exceptions import SimulationDivergedError
from nnsmc_pin.simulation.resolved_run import SimulationSpec
from nnsmc_pin.simulation.result import SimulationResult, record_engine
from nnsmc_pin.simulation.run_log import RunLog, assemble_result
from nnsmc_pin.trajectory import (
    ReferenceSample,
    SinusoidalReference,
    SplineReference,
    reference_table,
)

Vector = NDArray[np.float64]


_CHECK_BLOCK = 64
"""Logged samples between two divergence checks."""


def run_python(
    spec: SimulationSpec, progress: Callable[[float], None] | None = None
) -> SimulationResult:
    """The Python engine: the reference loop, the paper's equations in one readable place.

    Raises:
        SimulationDivergedError: As :func:`simulate`.
    """
    mode, dt, _, steps, _, every, substeps = spec.timing
    plant, controller, limits = spec.plant, spec.controller, spec.limits
    nv = plant.nv
    q_table, v_table, a_table = reference_table(spec.reference, spec.times())
    q, v = spec.q0.copy(), spec.v0.copy()
    rows = spec.rows
    log = RunLog.empty(rows, nv, spec.measurement is not None)
    log.initial_gains = {name: np.array(value) for name, value in controller.adapted_gains().items()}
    change_steps, change_masses = plant.payload.changes(dt, steps)
    change_steps = np.append(change_steps, steps + 1)
    adapt = spec.adapt
    torque, update, gains = controller.torque, controller.update, controller.adapted_gains
    accel_plant = plant.accel
    actuators = plant.actuators
    limited = actuators.limited
    report = max(1, steps // 100)
    change = 0

    def check(row: int) -> None:
        error = log.divergence(log.checked, row + 1, limits, plant, every * dt)
        log.checked = row + 1
        if error is not None:
            raise error

    def load_payload(k: int) -> None:
        nonlocal change
        while k >= change_steps[change]:
            plant.load_payload(float(change_masses[change]))
            change += 1

    with np.errstate(over="ignore", invalid="ignore"):
        if mode == "sampled":
            sensor = spec.measurement.sensor(dt, nv) if spec.measurement is not None else None
            load_payload(0)
            plant.start(q, v)
            substeps = plant.substeps_for(dt, substeps)
            # The period's order is the controller step's (controllers/controller_step.py), with the
            # kernel's sampled_step_spec: no limits (the plant applies its own), no bounds, any gap,
            # so its guards only keep a non-finite state's update out, as the kernel's do; the run's
            # divergence check stays the judge. The reference is this period's row of the table.
            k = 0
            step = ControllerStep(
                controller,
                lambda t: ReferenceSample(q_table[k], v_table[k], a_table[k]),
                guards=InputGuards(max_missed=sys.maxsize),
                adapt=adapt,
                safe=SafeCommand.ZERO,
                dt=dt,
            )
            for k in range(steps):
                t = k * dt
                if sensor is None:
                    q_read, v_read = q, v
                else:
                    q_read, v_read = sensor.measure(q)
                step.command(t, q_read, v_read)
                tau_cmd = step.law_torque
                tau = plant.hold(tau_cmd, dt)
                if k % every == 0:
                    row = k // every
                    log.record(row, q, v, tau, tau_cmd, gains(), q_read, v_read)
                    log.record_signals(row, plant.signals())
                    if row % _CHECK_BLOCK == _CHECK_BLOCK - 1:
                        check(row)
                step.adapt()  # the law's update of a non-faulted command, unless frozen
                load_payload(k)
                q, v = plant.advance(t, q, v, dt, substeps)
                if progress is not None and k % report == 0:
                    progress(k / steps)
        else:
            assert spec.integrator is not None
            integrator = spec.integrator
            integrator.reset()
            reference = _stage_reference(spec.reference)
            advance = integrator.advance
            clip = actuators.clip if limited else (lambda tau: tau)
            restarts = integrator.restarts
            controller_jumps = adapt and controller.torque_jumps
            reference_jumps = _reference_breaks(spec.reference, dt, steps)
            payload_jumps = set(change_steps.tolist())

            def closed_loop(t: float, q: Vector, v: Vector, sign: Vector | None = None) -> Vector:
                return accel_plant(q, v, clip(torque(t, q, v, reference(t))), sign)

            def restart_at(k: int) -> bool:
                jump = k == 0 or k == steps or controller_jumps or k in payload_jumps
                jump = jump or reference_jumps is None or k in reference_jumps
                return restarts(jump)

            restart, stop = True, 0
            for k in range(steps):
                t = k * dt
                ref = ReferenceSample(q_table[k], v_table[k], a_table[k])
                load_payload(k)
                tau_cmd = torque(t, q, v, ref)
                tau = clip(tau_cmd)
                if k % every == 0:
                    row = k // every
                    log.record(row, q, v, tau, tau_cmd, gains(), q, v)
                    if row % _CHECK_BLOCK == _CHECK_BLOCK - 1:
                        check(row)
                if stop <= k:  # the next instant where the integrator restarts
                    stop = k + 1
                    while not restart_at(stop):
                        stop += 1
                try:
                    q_next, v_next = advance(
                        closed_loop,
                        t,
                        (k + 1) * dt,
                        q,
                        v,
                        accel_plant(q, v, tau) if restart else None,
                        plant.mass,
                        restart=restart,
                        stop_at=stop * dt,
                    )
                except SimulationDivergedError:
                    check(k // every)  # a logged sample out of bounds is the clearer report
                    raise
                if adapt:
                    update(t, q, v, ref, tau_cmd)
                q, v, restart = q_next, v_next, stop == k + 1
                if progress is not None and k % report == 0:
                    progress(k / steps)
    check(rows - 1)
    if progress is not None:
        progress(1.0)
    return record_engine(assemble_result(spec, log), "python", pin.__version__)


def _reference_breaks(reference: object, dt: float, steps: int) -> set[int] | None:
    """The control instants ``k`` (0 < k < steps) at a break of a piecewise reference.

    A spline's higher derivatives jump at its breaks, and a Dormand-Prince step across one loses
    its order, so that its error control makes the run sensitive to rounding: the integrator
    restarts at the breaks that are control instants. A sinusoid has none; for a reference of
    another kind, whose smoothness is unknown, None: every instant is a restart. The kernel's
    twin is ``reference_breaks`` in ``simulation/simulator.hpp``.
    """
    if isinstance(reference, SinusoidalReference):
        return set()
    if not isinstance(reference, SplineReference):
        return None
    breaks = np.asarray(reference.breaks, dtype=float)
    instants = np.rint(breaks / dt)
    at_instant = (np.abs(instants * dt - breaks) <= 1e-9 * dt) & (instants > 0) & (instants < steps)
    return set(instants[at_instant].astype(int).tolist())


def _stage_reference(
    reference: Callable[[float], ReferenceSample],
) -> Callable[[float], ReferenceSample]:
    """``t -> ReferenceSample`` for the integrator stages: the sinusoid's own fast path if it has one."""
    if isinstance(reference, (SinusoidalReference, SplineReference)):
        return reference.sampler()
    return reference
