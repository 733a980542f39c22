"""The bench's right-hand side and its ledger's rates: what every element does at one state.

With the torque command ``tau*`` held by the 1 kHz controller:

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
   outside the state (``HydraulicPlant.spool_memory``, updated once per period at ``hold``);
8. supply (:mod:`.supply`): ``p_s'`` from the pump, its relief valve and the valves' draw;
9. the ledger's rates (:mod:`.balances`): every element's oil and energy.

The functions take the plant's parts as an argument (:class:`~.parts.BenchParts`); the kernel's
twin is ``HydraulicPlant::terms`` and ``rates`` in ``src/cpp/plants.cpp``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.plant.hydraulics import supply
from nnsmc_pin.plant.hydraulics.end_stop import end_stop_force
from nnsmc_pin.plant.hydraulics.parts import BenchParts, kinematics, pressures_in, split, volumes
from nnsmc_pin.plant.hydraulics.port_valves import check_flow, relief_flow
from nnsmc_pin.plant.hydraulics.seal_friction import seal_friction_force

Vector = NDArray[np.float64]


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


def held_command(
    parts: BenchParts,
    tau_ref: Vector,
    jacobian: Vector,
    ydot: Vector,
    p_a: Vector,
    p_b: Vector,
    volume_a: Vector,
    volume_b: Vector,
) -> Vector:
    """The valve commands ``u`` at one state of the period [-], shape (n,): the inner loop's."""
    if parts.safe:  # the safe command (HydraulicPlant.hold_safe): the valves closed, in every mode
        return np.zeros(parts.nv)
    if parts.loop_rate > 0.0:  # the sampled loop's command, held between its samples
        return parts.loop_command.copy()
    return parts.inner_loop.command(tau_ref, jacobian, ydot, p_a, p_b, volume_a, volume_b)


def terms(parts: BenchParts, x: Vector, tau_ref: Vector) -> HydraulicTerms:
    """Everything but the accelerations at state ``x`` under command ``tau_ref`` [N m]."""
    q, v, _, _, x_v, _, p_supply = split(parts.nv, x)
    fluid, arrays, oil = parts.parameters.fluid, parts.arrays, parts.oil
    y, jacobian = kinematics(parts, q)
    ydot = jacobian * v
    a_a, a_b = arrays.area_a, arrays.area_b
    volume_a, volume_b = volumes(arrays, y)
    p_a, p_b = pressures_in(oil, parts.nv, x, volume_a, volume_b)
    stop = end_stop_force(
        y, ydot, arrays.stop_low, arrays.stop_high, arrays.stop_stiffness, arrays.stop_damping
    )
    seal = seal_friction_force(parts.seal_friction, ydot, p_a, p_b)
    torque = jacobian * (a_a * p_a - a_b * p_b - seal + stop)  # eq. (5)
    command = held_command(parts, tau_ref, jacobian, ydot, p_a, p_b, volume_a, volume_b)
    ps, pt = float(p_supply[0]), fluid.tank_pressure
    supply_a, a_tank, supply_b, b_tank = parts.valve.edges(x_v, p_a, p_b, ps, pt)
    flow_a, flow_b = supply_a - a_tank, supply_b - b_tank
    leakage = arrays.leakage * (p_a - p_b)
    relief_a, relief_b = relief_flow(parts.ports, p_a), relief_flow(parts.ports, p_b)
    check_a, check_b = check_flow(parts.ports, p_a, pt), check_flow(parts.ports, p_b, pt)
    rate_a = flow_a - leakage - relief_a + check_a
    rate_b = flow_b + leakage - relief_b + check_b
    draw = supply_a + supply_b
    spec = parts.supply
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


def rates(
    parts: BenchParts, x: Vector, tau_ref: Vector, sign: Vector | None = None
) -> tuple[Vector, Vector]:
    """``(x', ledger')`` at state ``x`` under the held command ``tau_ref`` [N m].

    ``sign`` holds the sign of the Coulomb friction (:meth:`~nnsmc_pin.plant.plant.Plant.accel`),
    for linearizations.
    """
    rate, ledger_rate, _ = rates_and_terms(parts, x, tau_ref, sign)
    return rate, ledger_rate


def rates_and_terms(
    parts: BenchParts, x: Vector, tau_ref: Vector, sign: Vector | None = None
) -> tuple[Vector, Vector, HydraulicTerms]:
    """:func:`rates` and the :func:`terms` they came from (which the kinks' location reads)."""
    q, v, _, _, x_v, x_v_rate, _ = split(parts.nv, x)
    terms_x = terms(parts, x, tau_ref)
    acceleration = parts.accel(q, v, terms_x.torque, sign)
    target = parts.valve.played(terms_x.command, parts.spool_memory)
    spool = parts.valve.spool_acceleration(target, x_v, x_v_rate)
    rate = np.concatenate(
        (
            v,
            acceleration,
            terms_x.content_a_rate,
            terms_x.content_b_rate,
            x_v_rate,
            spool,
            terms_x.supply_rate,
        )
    )
    return rate, terms_x.ledger_rate, terms_x


def pressure_rates(parts: BenchParts, x: Vector, tau_ref: Vector) -> tuple[Vector, Vector]:
    """``(p_a', p_b')`` [Pa/s] at state ``x``: ``beta_e / V (c' sigma - V')`` (0 in vapour)."""
    terms_x = terms(parts, x, tau_ref)
    oil, arrays = parts.oil, parts.arrays
    values = []
    for p, volume, content_rate, volume_rate in (
        (terms_x.p_a, terms_x.volume_a, terms_x.content_a_rate, arrays.area_a * terms_x.ydot),
        (terms_x.p_b, terms_x.volume_b, terms_x.content_b_rate, -arrays.area_b * terms_x.ydot),
    ):
        sigma = oil.specific_volume(p)
        rate = oil.bulk_modulus_at(p) / volume * (content_rate * sigma - volume_rate)
        values.append(np.where(p > oil.vapour_pressure, rate, 0.0))
    return values[0], values[1]
