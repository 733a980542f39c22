"""From a joint-torque command to a valve command: the torque loop, the direct and the valve mode.

The paper's controllers compute joint torques; on the hydraulic arm they run over an inner loop per
actuator. Both loops work in actuator space, with the force ``F = tau / J`` (``J = 1`` for a rotary
drive, ``J_a3`` of eq. 4 for the cylinder) and are evaluated continuously, inside the plant's
right-hand side: they stand for the analog force loop of a servo amplifier (the bench's SVA-R-1)
with ideal pressure sensors and the actuator's true velocity. The outer controller, at 1 kHz, only
holds the torque command between its samples.

Torque loop (``mode = "torque"``), after Boaventura et al. (2012): a proportional force loop plus
the load-velocity compensation, scaled by the inverse of the flow equation. From the chamber
equations (:mod:`.chamber`) and the valve flows (:mod:`.servo_valve`), the rate of the hydraulic
force ``F_h = p_a A_a - p_b A_b`` is, for a spool opening ``x`` and no leakage::

    F_h' = beta k_v x (A_a g_a / V_a + A_b g_b / V_b) - beta y' (A_a^2 / V_a + A_b^2 / V_b)

The loop asks for ``F_h' = omega_f (F* - F_h)`` and solves for ``x``: the ``y'`` term is the
load-velocity compensation (the flow the moving load takes away, which a plain force loop would
see as a disturbance), the ``g`` terms invert the flow equation at the current pressures, and the
leakage term is added likewise. With an ideal valve the closed force loop is first order with
bandwidth ``omega_f``; the spool's lag (``2 zeta / omega_v``) and the valve's saturation make the
real one slower, which :func:`~nnsmc_pin.plant.hydraulics.bandwidth.torque_bandwidth` measures.

Sampled torque loop (``rate > 0``): the same law run by a digital controller at ``rate``, its
command held between samples (the spool follows the held command), from pressure sensors with
white noise (``pressure_noise``, :mod:`.sensor_noise`), with the nominal model every mode uses:
the liquid's bulk modulus without the air, and the supply's nominal pressure, not the supply
node's (so the continuous loop's inverse is no longer exact either). A PI
(``integral_time = T_i > 0``) adds the integral of the measured force error,
``I_{k+1} = I_k + (T_s / T_i) (F* - F~_h)``, to the error the law asks the loop to close, as
Boaventura et al. do; it removes the steady error the model mismatch and the leakage leave.

Direct mode (``mode = "direct"``): the static inverse of the flow equation, without pressure
feedback. The command gives the chamber pressures ``p_a*, p_b*`` that produce ``F*`` around the
mid pressure ``(p_s + p_t) / 2``; the valve opening is the one that, at those pressures, passes the
steady flow ``A_a y' + Q_leak``. The force then follows from the leakage's pressure gain and the
integral action of the chambers, not from a loop: expect a slow, load-dependent torque response.

Valve mode (``mode = "valve"``): the paper's Section 5 hardware. The computer's command goes
through the servo-valve amplifier (an SVA-R-1) to the spool, and nothing measures pressure. The
torque command becomes a valve command by a static gain, the inverse of the actuator's stall
force in the command's direction (Merritt 1967; the stall forces of :mod:`.capacity`)::

    u = F* / F_max  (F* >= 0),   u = F* / |F_min|  (F* < 0)
    F_max = A_a p_s - A_b p_t,   |F_min| = A_b p_s - A_a p_t

so full opening is commanded exactly at the largest force the actuator can hold against a
blocked load, and the valve saturates where the command leaves the actuator's capacity. The
choice: a static gain has to come from something the bench's designer knows without a pressure
sensor; the stall force is that, and it makes the controllers' torque units mean "the fraction
of the actuator's strength" on every joint. What it does not do is make the valve a torque
source: an opening sets a flow, i.e. a velocity, so the torque-designed controllers act on the
valve as a velocity command, and the hydraulic stiffness, not a loop, turns it into force.

The optional flow-linearizing feed-forward (``flow_feedforward = true``) adds the opening that
passes the flow ``A_a y'`` the actuator's motion takes at the nominal mid pressure ``p_a = p_b =
(p_s + p_t) / 2`` (:meth:`ServoValve.opening_for`, the inverse the direct mode uses): it uses
only the valve's and the actuator's nominal parameters (the bench's own; it has no separate
nominal hydraulic model) and the encoder velocity, never a pressure. With it the motion no
longer builds pressure by itself and the command sets the force's rate instead. It is off by
default: the paper describes no such term, only the amplifier, and the default should be the
paper's hardware. As the other loops, this runs inside the continuous right-hand side, with the
true velocity standing for the encoder's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.plant.hydraulics.actuator_arrays import ActuatorArrays
from nnsmc_pin.plant.hydraulics.parameters import FluidParameters, InnerLoopMode
from nnsmc_pin.plant.hydraulics.servo_valve import ServoValve, signed_sqrt

Vector = NDArray[np.float64]

_MIN_JACOBIAN = 1e-4
"""Smallest ``|J|`` [m/rad] the loops divide by (the cylinder's Jacobian vanishes at q3 = 0)."""


def actuator_force(tau: Vector, jacobian: Vector) -> Vector:
    """``F = tau / J`` [N or N m], with ``|J|`` kept above 1e-4 and its sign. Shape (n,)."""
    safe = np.where(jacobian >= 0.0, 1.0, -1.0) * np.maximum(np.abs(jacobian), _MIN_JACOBIAN)
    return tau / safe


@dataclass(frozen=True)
class InnerLoopSpec:
    """The kernel record of the inner loops (``inner_loop.hpp``).

    The mode, the torque loop's bandwidth omega_f [rad/s], the valve mode's flow feed-forward on or
    off, and the sampled torque loop's rate [Hz] (0: continuous), sensor noise [Pa], integral time
    [s] and noise seed.
    """

    mode: InnerLoopMode
    force_bandwidth: float
    flow_feedforward: bool
    rate: float
    pressure_noise: float
    integral_time: float
    noise_seed: int


@dataclass(frozen=True)
class InnerLoop:
    """The inner loops of all actuators, vectorized over the joints.

    The loop reads the fluid and the actuator arrays of its plant, the objects themselves (not
    copies): :class:`~nnsmc_pin.plant.hydraulics.plant.HydraulicPlant` passes its
    ``parameters.fluid`` and ``arrays``, the ones its right-hand side and the kernel read.

    Attributes:
        valve: The valves (flow coefficient, laminar transition).
        mode: ``"torque"``, ``"direct"`` or ``"valve"``.
        force_bandwidth: ``omega_f`` [rad/s] of the torque loop.
        fluid: The plant's fluid: ``p_s``, ``p_t``, ``beta``.
        arrays: The plant's actuator arrays: ``A_a``, ``A_b``, ``C_l``.
        flow_feedforward: The valve mode's flow-linearizing feed-forward.
        rate: The torque loop's sampling rate [Hz]; 0: continuous (module docstring).
        pressure_noise: The sampled loop's sensors' noise, standard deviation [Pa].
        integral_time: The sampled loop's integral time [s]; 0: none.
        noise_seed: The seed of the sensors' noise.
    """

    valve: ServoValve
    mode: str
    force_bandwidth: float
    fluid: FluidParameters
    arrays: ActuatorArrays
    flow_feedforward: bool = False
    rate: float = 0.0
    pressure_noise: float = 0.0
    integral_time: float = 0.0
    noise_seed: int = 0

    @property
    def bulk_modulus(self) -> float:
        """``beta`` [Pa], the fluid's."""
        return self.fluid.bulk_modulus

    @property
    def supply_pressure(self) -> float:
        """``p_s`` [Pa], the fluid's."""
        return self.fluid.supply_pressure

    @property
    def tank_pressure(self) -> float:
        """``p_t`` [Pa], the fluid's."""
        return self.fluid.tank_pressure

    @property
    def area_a(self) -> Vector:
        """``A_a`` per actuator [m^2 or m^3/rad], the arrays'. Shape (n,)."""
        return self.arrays.area_a

    @property
    def area_b(self) -> Vector:
        """``A_b`` per actuator [m^2 or m^3/rad], the arrays'. Shape (n,)."""
        return self.arrays.area_b

    @property
    def leakage(self) -> Vector:
        """Cross-port leakage coefficients ``C_l`` [m^3/(s Pa)], the arrays'. Shape (n,)."""
        return self.arrays.leakage

    def kernel_spec(self) -> InnerLoopSpec:
        """What the kernel's ``inner_loop.hpp`` reads (:mod:`nnsmc_pin.boundary`)."""
        return InnerLoopSpec(
            mode=InnerLoopMode(self.mode),
            force_bandwidth=self.force_bandwidth,
            flow_feedforward=self.flow_feedforward,
            rate=self.rate,
            pressure_noise=self.pressure_noise,
            integral_time=self.integral_time,
            noise_seed=self.noise_seed,
        )

    def force_error(self, tau_ref: Vector, jacobian: Vector, p_a: Vector, p_b: Vector) -> Vector:
        """``F* - F_h`` [N or N m] at chamber pressures ``p_a, p_b``. Shape (n,)."""
        return actuator_force(tau_ref, jacobian) - (self.area_a * p_a - self.area_b * p_b)

    def command(
        self,
        tau_ref: Vector,
        jacobian: Vector,
        ydot: Vector,
        p_a: Vector,
        p_b: Vector,
        volume_a: Vector,
        volume_b: Vector,
        integral: Vector | float = 0.0,
    ) -> Vector:
        """The valve command ``u`` (fraction of full opening, unsaturated) per actuator. Shape (n,).

        The valve mode reads neither the pressures nor the volumes. ``integral`` [N or N m] is the
        sampled torque loop's integral term, added to the force error.
        """
        force_ref = actuator_force(tau_ref, jacobian)
        if self.mode == "direct":
            return self._direct(force_ref, ydot)
        if self.mode == "valve":
            return self._valve(force_ref, ydot)
        wanted = self._flow_demand(force_ref, ydot, p_a, p_b, volume_a, volume_b, integral)
        drop_a, drop_b = self._gain_drops(wanted, p_a, p_b)
        tr = self.valve.parameters.transition_pressure
        a_a, a_b = self.area_a, self.area_b
        g_a, g_b = np.abs(signed_sqrt(drop_a, tr)), np.abs(signed_sqrt(drop_b, tr))
        gain = self.valve.flow_coefficient * (a_a * g_a / volume_a + a_b * g_b / volume_b)
        return wanted / np.maximum(gain, 1e-12)

    def branches(
        self,
        tau_ref: Vector,
        jacobian: Vector,
        ydot: Vector,
        p_a: Vector,
        p_b: Vector,
        volume_a: Vector,
        volume_b: Vector,
    ) -> tuple[Vector, Vector, Vector]:
        """The values at whose zeros :meth:`command` is continuous but not smooth; each shape (n,).

        First the one whose sign picks the formula's branch: the torque loop's flow demand (which
        edges its gain is computed from), the direct mode's flow, the valve mode's ``F*`` (the stall
        force's direction), times ``y'`` with the flow feed-forward (whose edges follow the motion;
        a product is zero where either factor is). Then the torque loop's two pressure drops under
        the gain's square roots, ``(p_s - p_a, p_b - p_t)`` forward and ``(p_a - p_t, p_s - p_b)``
        back (nominal ``p_s``, ``p_t``), whose magnitudes it takes; 1 in the other modes. Each is a
        kink of the spool's acceleration (:mod:`.kinks`).
        """
        force_ref = actuator_force(tau_ref, jacobian)
        ones = np.ones_like(force_ref)
        if self.mode == "direct":
            return self._direct_flow(ydot, *self._direct_pressures(force_ref)), ones, ones
        if self.mode == "valve":
            return (force_ref * ydot if self.flow_feedforward else force_ref), ones, ones
        wanted = self._flow_demand(force_ref, ydot, p_a, p_b, volume_a, volume_b)
        drop_a, drop_b = self._gain_drops(wanted, p_a, p_b)
        return wanted, drop_a, drop_b

    def _gain_drops(self, wanted: Vector, p_a: Vector, p_b: Vector) -> tuple[Vector, Vector]:
        """The pressure drops [Pa] across the edges the torque loop's gain assumes open. Shape (n,)."""
        ps, pt = self.supply_pressure, self.tank_pressure
        forward = wanted >= 0.0
        return np.where(forward, ps - p_a, p_a - pt), np.where(forward, p_b - pt, ps - p_b)

    def _flow_demand(
        self,
        force_ref: Vector,
        ydot: Vector,
        p_a: Vector,
        p_b: Vector,
        volume_a: Vector,
        volume_b: Vector,
        integral: Vector | float = 0.0,
    ) -> Vector:
        """The torque loop's wanted ``sum_k A_k c_k' / V_k`` [1/s] (module docstring). Shape (n,)."""
        a_a, a_b, beta = self.area_a, self.area_b, self.bulk_modulus
        force = a_a * p_a - a_b * p_b
        wanted = self.force_bandwidth * (force_ref - force + integral) / beta
        wanted = wanted + ydot * (a_a * a_a / volume_a + a_b * a_b / volume_b)
        leakage = self.leakage * (p_a - p_b)
        return wanted + leakage * (a_a / volume_a + a_b / volume_b)

    def _direct(self, force_ref: Vector, ydot: Vector) -> Vector:
        p_a, p_b = self._direct_pressures(force_ref)
        flow = self._direct_flow(ydot, p_a, p_b)
        ps, pt = self.supply_pressure, self.tank_pressure
        return self.valve.opening_for(flow, p_a, p_b, ps, pt, self.area_b / self.area_a)

    def _direct_pressures(self, force_ref: Vector) -> tuple[Vector, Vector]:
        """The chamber pressures that give ``F*`` about the mid pressure, within tank and supply."""
        ps, pt = self.supply_pressure, self.tank_pressure
        mid = 0.5 * (ps + pt)
        shift = (force_ref - mid * (self.area_a - self.area_b)) / (self.area_a + self.area_b)
        return np.clip(mid + shift, pt, ps), np.clip(mid - shift, pt, ps)

    def _direct_flow(self, ydot: Vector, p_a: Vector, p_b: Vector) -> Vector:
        """The direct mode's steady flow into chamber a [m^3/s] at those pressures."""
        return self.area_a * ydot + self.leakage * (p_a - p_b)

    def _valve(self, force_ref: Vector, ydot: Vector) -> Vector:
        ps, pt = self.supply_pressure, self.tank_pressure
        a_a, a_b = self.area_a, self.area_b
        stall = np.where(force_ref >= 0.0, a_a * ps - a_b * pt, a_b * ps - a_a * pt)
        command = force_ref / stall
        if not self.flow_feedforward:
            return command
        mid = np.full_like(ydot, 0.5 * (ps + pt))
        return command + self.valve.opening_for(a_a * ydot, mid, mid, ps, pt, a_b / a_a)
