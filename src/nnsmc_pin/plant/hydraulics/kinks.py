"""The bench's kinks: the switching functions whose zeros are its right-hand side's non-smooth points.

The bench's rates are continuous but not smooth everywhere: a valve edge opens, a port valve
cracks, a clamp takes hold. Across such a point an error-controlled step's embedded estimate misses
its true error (issue 26: about 20 times, and NNSMC's valve-mode run ended 2.1e-3 rad from
converged RK4 within 1 s). Each kink is the zero of one switching function of the state, and
:func:`switching_values` returns them all, in a fixed order, per joint:

1. the spool's target ``w`` (the command through the valve's play) at its saturation, ``w -/+ 1``
   (``sat`` of :meth:`~.servo_valve.ServoValve.spool_acceleration`);
2. the spool at its mechanical end, ``x_v -/+ 1`` (the clip of
   :meth:`~.servo_valve.ServoValve.opening` and of the underlapped edges);
3. the metering edges opening at the centre, ``x_v -/+ d`` with ``d`` the overlap or the underlap
   (``d = 0``: the centre crossing, twice);
4. the relief valves cracking, ``p - p_relief``, chambers a and b (:mod:`.port_valves`);
5. the check valves cracking, ``p_t - p_check - p``, a and b;
6. a chamber reaching the vapour pressure, ``V / c - sigma(p_v)`` (the floor of
   :meth:`~.chamber.Oil.pressure`), a and b;
7. the end stops' contact, ``y - y_low`` and ``y - y_high``, and its release, where the clipped
   Kelvin-Voigt force ``k (y_stop - y) - d y'`` of :func:`~.end_stop.end_stop_force` passes zero,
   low and high;
8. the chamber volumes at their floor, ``V - V_0 / 2``, a and b (:func:`~.parts.volumes`);
9. the Coulomb friction's sign, ``q'`` (1 on a joint without it; :mod:`nnsmc_pin.plant.friction`);
10. the inner loop's branch (the first of :meth:`~.inner_loop.InnerLoop.branches`: the torque loop's
    flow demand, whose sign picks the edges its gain is computed from; the valve mode's force
    direction; the direct mode's flow), and
11. the torque loop's two pressure drops under its gain's square roots, a and b, kinks of the spool's
    acceleration (all three 1 where the command is held: the sampled loop, the safe command; and
    for an inner loop of the user's without a ``branches`` method, whose kinks are not located);

then the supply's two: its relief valve cracking, ``p_s - p_relief``, and the accumulator's gas at
its pre-charge (:mod:`.supply`). Items 7 and 9 are jumps of the acceleration (the stops' damping
at contact, the friction's sign), the others kinks. Items 10 and 11 were found by measurement
(issue 26): across them a step's true error in the spool velocity was up to 87 times its
estimate, in NNSMC's torque-loop run (a step's result against 64 RK4 steps over it). Not located:
the seals' Stribeck friction, the spool's slew limit and the play, off by default.

:mod:`.stepping` replaces a step over which any of them changes sign by a step to just before the
first zero and a short one across it (:func:`~nnsmc_pin.plant.kink_location.kink_plan`). The
kernel's twin is ``HydraulicPlant::switches`` in ``src/cpp/hydraulic_stepping.cpp``, in the same order
of operations.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.plant.hydraulics.parameters import ATMOSPHERIC_PRESSURE
from nnsmc_pin.plant.hydraulics.parts import BenchParts, split
from nnsmc_pin.plant.hydraulics.rates import HydraulicTerms

Vector = NDArray[np.float64]

JOINT_SWITCHES = 22
"""Switching functions per joint (module docstring, items 1-11)."""

SUPPLY_SWITCHES = 2
"""Switching functions of the supply node."""


def switch_count(n: int) -> int:
    """The length of :func:`switching_values` for ``n`` joints."""
    return JOINT_SWITCHES * n + SUPPLY_SWITCHES


def switching_values(parts: BenchParts, x: Vector, terms_x: HydraulicTerms) -> Vector:
    """The bench's switching functions at state ``x``, shape (22 n + 2,).

    ``terms_x`` are the right-hand side's terms at ``x`` under the held command
    (:func:`~.rates.terms`). Grouped by function, each group one entry per joint (module
    docstring); a kink of the right-hand side lies where an entry passes zero.
    """
    n = parts.nv
    _, v, c_a, c_b, x_v, _, p_supply = split(n, x)
    arrays, oil, ports = parts.arrays, parts.oil, parts.ports
    fluid, valve = parts.parameters.fluid, parts.valve.parameters
    y, ydot, p_a, p_b = terms_x.y, terms_x.ydot, terms_x.p_a, terms_x.p_b
    target = parts.valve.played(terms_x.command, parts.spool_memory)
    edge = valve.overlap if valve.overlap > 0.0 else valve.underlap
    relief, check = ports.relief_pressure, fluid.tank_pressure - ports.check_cracking
    vapour = float(oil.specific_volume(np.array(oil.vapour_pressure)))
    low, high, k, d = arrays.stop_low, arrays.stop_high, arrays.stop_stiffness, arrays.stop_damping
    half_dead = 0.5 * arrays.dead_volume
    p_s = float(p_supply[0])
    # 1 where the command is held (rates.held_command), or where a user's inner loop has no branches
    branches: tuple[Vector, ...] = (np.ones(n),) * 3
    branches_of = getattr(parts.inner_loop, "branches", None)
    if not (parts.safe or parts.loop_rate > 0.0) and branches_of is not None:
        volume_a, volume_b = terms_x.volume_a, terms_x.volume_b
        branches = branches_of(parts.tau_ref, terms_x.jacobian, ydot, p_a, p_b, volume_a, volume_b)
    return np.concatenate(
        (
            target - 1.0,
            target + 1.0,
            x_v - 1.0,
            x_v + 1.0,
            x_v - edge,
            x_v + edge,
            p_a - relief,
            p_b - relief,
            check - p_a,
            check - p_b,
            terms_x.volume_a / c_a - vapour,
            terms_x.volume_b / c_b - vapour,
            y - low,
            y - high,
            k * (low - y) - d * ydot,
            k * (high - y) - d * ydot,
            arrays.dead_volume + arrays.area_a * (y - arrays.travel_low) - half_dead,
            arrays.dead_volume + arrays.area_b * (arrays.travel_high - y) - half_dead,
            np.where(parts.friction.coulomb > 0.0, v, 1.0),
            *branches,
            [
                p_s - parts.supply.relief_pressure,
                p_s + ATMOSPHERIC_PRESSURE - parts.supply.accumulator_precharge,
            ],
        )
    )
