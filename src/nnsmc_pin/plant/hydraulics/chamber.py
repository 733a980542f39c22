"""The actuator chambers: oil with entrained air, its vapour pressure, and the energy it stores.

State. A chamber's state is its *oil content* ``c`` [m^3]: the volume its oil (liquid and the air
it carries) would take at atmospheric pressure. Flows are measured in the same unit, so a
chamber's balance is ``c' = sum of the flows in`` exactly, and the integrator, whose steps are
linear in the rates, conserves oil to rounding (:mod:`.balances`). The pressure is a function of
the content and the chamber's volume ``V``, never a state held at a bound.

Equation of state (the entrained-air model of Merritt 1967, sec. 2.6, and Jelali and Kroll 2003,
sec. 3.3: a liquid of bulk modulus ``beta`` carrying a volume fraction ``alpha`` of free air at
atmospheric pressure, the air isothermal), per unit content, with ``p`` gauge and
``P = p + p_atm`` absolute::

    sigma(p) = V / c = (1 - alpha) (1 - p / beta) + alpha p_atm / P

The liquid's compressibility is linearized (``p / beta`` stays below 3 % on the bench). The
effective bulk modulus ``beta_e = -sigma / (dsigma/dp)`` is ``beta (1 - p / beta)`` without air,
and with ``alpha = 0.5 %`` is 2 % below ``beta`` at 50 bar and 1/35 of it at atmospheric pressure.
The inverse is explicit, the positive root of ``b P^2 - (a - r) P - alpha p_atm = 0`` with ``r = V / c``,
``a = (1 - alpha)(1 + p_atm / beta)`` and ``b = (1 - alpha) / beta`` (:func:`pressure`).

Cavitation. The pressure does not fall below the oil's vapour pressure ``P_v``: where ``r``
exceeds ``sigma(p_v)``, vapour fills the extra volume at ``p_v`` (its mass is neglected). The
anti-cavitation check valves (:mod:`.port_valves`) refill a chamber from the return line before
that, when they are fitted.

Energy. A unit of content stores ``e = -int p dsigma`` (gauge, so the atmosphere's share is not
counted), which for this equation of state is::

    e(p) = (1 - alpha) p^2 / (2 beta) + alpha p_atm (ln(P / p_atm) + p_atm / P - 1)

and ``e(p_v) - p_v (r - sigma(p_v))`` in vapour. Oil crossing into a chamber at pressure ``p``
carries the enthalpy ``h = e + p sigma``, so a chamber's stored energy ``U = c (e - h_t)`` changes
as ``U' = c' (h - h_t) - p V'``: the flows' enthalpy less the work on the piston (``h_t`` is the
tank's, the energy's zero). A flow from ``p_1`` to ``p_2`` dissipates ``Q (h(p_1) - h(p_2))``,
which is ``Q (p_1 - p_2)`` to first order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.plant.hydraulics.parameters import ATMOSPHERIC_PRESSURE, FluidParameters

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class FluidSpec:
    """The kernel record of the oil (``chamber.hpp``).

    Supply and tank pressures [Pa] gauge, the liquid's bulk modulus [Pa], the air fraction [-] and
    the vapour pressure [Pa] gauge.
    """

    supply_pressure: float
    tank_pressure: float
    bulk_modulus: float
    air_fraction: float
    vapour_pressure: float


@dataclass(frozen=True)
class Oil:
    """The equation of state of :mod:`.chamber`, vectorized over chambers.

    Attributes:
        bulk_modulus: ``beta`` [Pa] of the liquid and the hoses.
        air_fraction: ``alpha`` [-] at atmospheric pressure.
        vapour_pressure: ``p_v`` [Pa] gauge (negative).
    """

    bulk_modulus: float
    air_fraction: float
    vapour_pressure: float

    @classmethod
    def of(cls, fluid: FluidParameters) -> Oil:
        """The oil of a bench's fluid parameters (vapour pressure made gauge)."""
        return cls(fluid.bulk_modulus, fluid.air_fraction, fluid.vapour_pressure - ATMOSPHERIC_PRESSURE)

    def specific_volume(self, p: Vector) -> Vector:
        """``sigma(p)`` [-], the volume of a unit content at gauge pressure ``p`` [Pa]."""
        alpha = self.air_fraction
        return (1.0 - alpha) * (1.0 - p / self.bulk_modulus) + alpha * ATMOSPHERIC_PRESSURE / (
            p + ATMOSPHERIC_PRESSURE
        )

    def pressure(self, ratio: Vector) -> Vector:
        """Gauge pressure [Pa] at ``r = V / c``, the inverse of :meth:`specific_volume` (or ``p_v``)."""
        alpha, beta, atm = self.air_fraction, self.bulk_modulus, ATMOSPHERIC_PRESSURE
        a = (1.0 - alpha) * (1.0 + atm / beta)
        b = (1.0 - alpha) / beta
        c = alpha * atm
        d = a - ratio
        root = np.sqrt(d * d + 4.0 * b * c)
        # the root without cancellation on either side of d = 0
        absolute = np.where(d >= 0.0, (d + root) / (2.0 * b), 2.0 * c / np.maximum(root - d, 1e-300))
        return np.maximum(absolute - atm, self.vapour_pressure)

    def compressibility(self, p: Vector) -> Vector:
        """``-dsigma/dp`` [1/Pa] at gauge ``p`` (liquid branch); ``beta_e = sigma / it``."""
        alpha, atm = self.air_fraction, ATMOSPHERIC_PRESSURE
        absolute = p + atm
        return (1.0 - alpha) / self.bulk_modulus + alpha * atm / (absolute * absolute)

    def bulk_modulus_at(self, p: Vector) -> Vector:
        """The effective bulk modulus ``beta_e = -sigma / (dsigma/dp)`` [Pa] at gauge ``p``."""
        return self.specific_volume(p) / self.compressibility(p)

    def energy(self, p: Vector) -> Vector:
        """``e(p)`` [J/m^3]: the energy a unit content stores at gauge ``p`` (liquid branch)."""
        alpha, atm = self.air_fraction, ATMOSPHERIC_PRESSURE
        absolute = p + atm
        air = alpha * atm * (np.log(absolute / atm) + atm / absolute - 1.0)
        return (1.0 - alpha) * p * p / (2.0 * self.bulk_modulus) + air

    def enthalpy(self, p: Vector) -> Vector:
        """``h(p) = e + p sigma`` [J/m^3]: the energy a unit content carries across a port."""
        return self.energy(p) + p * self.specific_volume(p)

    def stored_energy(self, content: Vector, volume: Vector, tank_pressure: float) -> Vector:
        """``U = c (e(r) - h_t)`` [J] of chambers of content ``c`` in volume ``V``, vapour included."""
        p = self.pressure(volume / content)
        vapour = self.vapour_pressure
        beyond = np.maximum(volume / content - self.specific_volume(np.full_like(p, vapour)), 0.0)
        per_content = self.energy(p) - vapour * beyond  # beyond > 0 only at p = p_v
        return content * (per_content - float(self.enthalpy(np.array(tank_pressure))))
