"""The servo valve: second-order spool dynamics and turbulent orifice flows.

Spool (Jelali and Kroll 2003, the usual reduced model of a servo valve's dynamics)::

    x_v'' = omega_v^2 (sat(u) - x_v) - 2 zeta omega_v x_v'

with ``u`` the command and ``x_v`` the spool position, both as fractions of the full opening, and
``sat`` the amplifier's saturation to ``[-1, 1]``. The orifice opening is the spool position
clipped to ``[-1, 1]`` (the spool's mechanical end) less the overlap ``o`` (a dead band)::

    x_e = sign(x_v) max(|clip(x_v)| - o, 0) / (1 - o)

so full opening still gives the rated flow.

Flows (Merritt 1967, the turbulent orifice equation ``Q = C_d A(x) sqrt(2 dp / rho)`` lumped into
``k_v``) of a 4-way critically centred valve with matched symmetric edges, positive into a
chamber::

    x_e >= 0:  Q_a =  k_v x_e g(p_s - p_a),   Q_b = -k_v x_e g(p_b - p_t)
    x_e <  0:  Q_a = -k_v |x_e| g(p_a - p_t), Q_b =  k_v |x_e| g(p_s - p_b)

``k_v = Q_n / sqrt(dp_n)`` from the rated flow ``Q_n`` at the rated drop ``dp_n`` per edge.

``g`` is the sign-safe square root ``sqrt(|dp|) sign(dp)``, with a laminar region: ``g(dp) = dp /
(dp^2 + dp_tr^2)^(1/4)``. It equals ``sqrt(|dp|) sign(dp)`` to within 0.5 % for ``|dp| > 10 dp_tr``
and has the finite slope ``1 / sqrt(dp_tr)`` at ``dp = 0``, where the turbulent law's slope is
infinite. Assumptions: no flow forces on the spool, matched edges, and a constant discharge
coefficient; the actuator's cross-port leakage is in :mod:`.chamber`.

Imperfections, each off (0) by default, since the paper gives no valve data:

* Null leakage as underlap ``u_0`` (Merritt 1967, the underlapped four-way valve; Eryilmaz and
  Wilson 2000 use the same underlapped-orifice picture for a servo valve's leakage around null):
  every metering edge is open by ``u_0`` at the centred spool, so all four edges pass oil while
  ``|x_v| < u_0``. With ``x = clip(x_v)`` and the edge openings normalized so that full opening
  still passes the rated flow::

      e_+ = max(x + u_0, 0) / (1 + u_0)     (P -> A and B -> T)
      e_- = max(u_0 - x, 0) / (1 + u_0)     (P -> B and A -> T)
      Q_a = k_v (e_+ g(p_s - p_a) - e_- g(p_a - p_t))
      Q_b = k_v (e_- g(p_s - p_b) - e_+ g(p_b - p_t))

  At ``u_0 = 0`` these are the critically centred flows above. The centred valve's leakage from
  supply to tank at ``p_a = p_b = p_s / 2`` (``p_t = 0``) is ``2 k_v u_0 / (1 + u_0) sqrt(p_s / 2)``,
  which is how a datasheet's null leakage gives ``u_0``; inside the null region the flow gain is
  twice the outer one, as for any underlapped valve. The inner loops do not know the underlap:
  their flow inverses stay those of the critically centred valve (a nominal model).
* Slew limit ``r`` [1/s]: the spool's velocity is bounded, ``|x_v'| <= r``. The second-order
  spool is written as a velocity loop, ``x_v'' = 2 zeta omega_v (c - x_v')`` with the velocity
  demand ``c = omega_v / (2 zeta) (sat(u) - x_v)``, which is the spool equation above exactly; the
  limit clips ``c`` to ``[-r, r]``, so ``x_v'`` (a first-order lag towards ``c``) never leaves
  ``[-r, r]`` once inside it, and the spool keeps its natural frequency and damping for small
  signals. The state layout is unchanged.
* Hysteresis ``h``: a play (backlash) operator of width ``h`` between the command and the spool's
  target (servo-valve datasheets state hysteresis as a few percent of the rated current; the
  play operator, a backlash, is the simplest rate-independent model of it). Its output is
  ``w = clip(w_0, u - h / 2, u + h / 2)``, with the memory ``w_0`` the output at the last control
  sample: the plant keeps ``w_0`` as a value updated once per control period, at its ``hold``,
  not as a state of the integrator, so within a period the target follows ``u`` continuously
  (the RK4 stages see a continuous right-hand side) and the play's memory is sampled at 1 kHz.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.plant.hydraulics.parameters import ValveParameters

Vector = NDArray[np.float64]


def signed_sqrt(dp: Vector, transition: float) -> Vector:
    """``sqrt(|dp|) sign(dp)`` with a laminar region below ``transition`` [Pa]; [sqrt(Pa)]."""
    return dp / np.sqrt(np.sqrt(dp * dp + transition * transition))


@dataclass(frozen=True)
class ValveSpec:
    """The kernel record of the servo valve (``servo_valve.hpp``).

    Spool natural frequency [rad/s], damping [-], overlap [-], laminar transition [Pa], flow coefficient
    [m^3/(s sqrt(Pa))], underlap [-], slew limit [1/s] (0: none) and hysteresis width [-].
    """

    omega: float
    damping: float
    overlap: float
    transition_pressure: float
    flow_coefficient: float
    underlap: float
    slew_limit: float
    hysteresis: float


@dataclass(frozen=True)
class ServoValve:
    """The valves of all joints, one per joint, vectorized over the joints.

    Attributes:
        parameters: The valve type.
    """

    parameters: ValveParameters

    def kernel_spec(self) -> ValveSpec:
        """What the kernel's ``servo_valve.hpp`` reads (:mod:`nnsmc_pin.boundary`)."""
        p = self.parameters
        return ValveSpec(
            omega=p.omega,
            damping=p.damping,
            overlap=p.overlap,
            transition_pressure=p.transition_pressure,
            flow_coefficient=p.flow_coefficient,
            underlap=p.underlap,
            slew_limit=p.slew_limit,
            hysteresis=p.hysteresis,
        )

    @property
    def flow_coefficient(self) -> float:
        """``k_v`` [m^3/(s sqrt(Pa))]."""
        return self.parameters.flow_coefficient

    def spool_acceleration(self, u: Vector, x: Vector, xdot: Vector) -> Vector:
        """``x_v''`` [1/s^2] of the spool for command ``u``, its slew limit applied. Shape (n,)."""
        w, zeta, limit = self.parameters.omega, self.parameters.damping, self.parameters.slew_limit
        target = np.minimum(np.maximum(u, -1.0), 1.0)
        if limit == 0.0:
            return w * w * (target - x) - 2.0 * zeta * w * xdot
        demand = np.minimum(np.maximum(w / (2.0 * zeta) * (target - x), -limit), limit)
        return 2.0 * zeta * w * (demand - xdot)

    def played(self, u: Vector, memory: Vector) -> Vector:
        """The play operator's output for command ``u`` and the last sample's output ``memory``.

        ``clip(memory, u - h / 2, u + h / 2)``, ``u`` itself without hysteresis. Shape (n,).
        """
        half = 0.5 * self.parameters.hysteresis
        if half == 0.0:
            return u
        return np.minimum(np.maximum(memory, u - half), u + half)

    def opening(self, x: Vector) -> Vector:
        """The effective orifice opening ``x_e`` in [-1, 1] for spool position ``x``. Shape (n,)."""
        x = np.minimum(np.maximum(x, -1.0), 1.0)
        o = self.parameters.overlap
        if o == 0.0:
            return x
        return np.sign(x) * np.maximum(np.abs(x) - o, 0.0) / (1.0 - o)

    def edges(
        self, x: Vector, p_a: Vector, p_b: Vector, p_s: float, p_t: float
    ) -> tuple[Vector, Vector, Vector, Vector]:
        """The four metering edges' flows [m^3/s] at spool position ``x``. Each shape (n,).

        Supply to a, a to tank, supply to b and b to tank, each positive in that direction.

        A critically centred spool opens one pair at a time (the other two pass nothing); an
        underlapped one passes through all four around its centre (the null leakage).
        """
        k, tr = self.parameters.flow_coefficient, self.parameters.transition_pressure
        underlap = self.parameters.underlap
        if underlap > 0.0:  # all four edges, the null leakage's
            x = np.minimum(np.maximum(x, -1.0), 1.0)
            e_plus = np.maximum(x + underlap, 0.0) / (1.0 + underlap)
            e_minus = np.maximum(underlap - x, 0.0) / (1.0 + underlap)
            return (
                k * e_plus * signed_sqrt(p_s - p_a, tr),
                k * e_minus * signed_sqrt(p_a - p_t, tr),
                k * e_minus * signed_sqrt(p_s - p_b, tr),
                k * e_plus * signed_sqrt(p_b - p_t, tr),
            )
        x_e = self.opening(x)
        forward = x_e >= 0.0
        return (
            np.where(forward, k * x_e * signed_sqrt(p_s - p_a, tr), 0.0),
            np.where(forward, 0.0, k * (-x_e) * signed_sqrt(p_a - p_t, tr)),
            np.where(forward, 0.0, k * (-x_e) * signed_sqrt(p_s - p_b, tr)),
            np.where(forward, k * x_e * signed_sqrt(p_b - p_t, tr), 0.0),
        )

    def flows(
        self, x: Vector, p_a: Vector, p_b: Vector, p_s: float, p_t: float
    ) -> tuple[Vector, Vector]:
        """The flows into chambers a and b [m^3/s] at spool position ``x`` (:meth:`edges`)."""
        supply_a, a_tank, supply_b, b_tank = self.edges(x, p_a, p_b, p_s, p_t)
        return supply_a - a_tank, supply_b - b_tank

    def opening_for(
        self, q_a: Vector, p_a: Vector, p_b: Vector, p_s: float, p_t: float, area_ratio: Vector
    ) -> Vector:
        """The static inverse of :meth:`flows`: the opening that passes ``q_a`` into chamber a.

        The return edge must pass ``area_ratio q_a`` out of b at the same opening; the valve
        opening is the one for whichever edge is limiting (the larger opening). Shape (n,).
        """
        k, tr = self.parameters.flow_coefficient, self.parameters.transition_pressure
        forward = q_a >= 0.0
        g_a = np.abs(signed_sqrt(np.where(forward, p_s - p_a, p_a - p_t), tr))
        g_b = np.abs(signed_sqrt(np.where(forward, p_b - p_t, p_s - p_b), tr))
        g = np.minimum(g_a, g_b / np.maximum(area_ratio, 1e-12))
        return q_a / (k * np.maximum(g, np.sqrt(tr) * 1e-3))
