"""The actuator chambers: pressure build-up with a constant bulk modulus.

For each chamber (Merritt 1967; Jelali and Kroll 2003), from mass conservation of an oil whose
density follows ``rho = rho_0 exp(p / beta)``, i.e. a constant effective bulk modulus ``beta``::

    p' = beta / V(y) (Q - V'(y) - Q_leak)

with ``Q`` the valve flow into the chamber, ``V(y)`` its volume at actuator position ``y`` (the dead
volume at its end of travel plus area times travel), and ``Q_leak = C_l (p_a - p_b)`` the cross-port
leakage, out of a and into b. Assumptions: ``beta`` does not depend on pressure (the hoses' and the
entrained air's compliance are lumped into one effective value, see ``bench.toml``), no external
leakage, no line dynamics (hoses are lumped volumes), isothermal oil.

The stored oil of a chamber is ``m = rho_0 V exp(p / beta)`` and ``m' = rho(p) (Q - Q_leak)``
exactly under this model; :func:`stored_mass` is what the mass-conservation check compares.

Pressure clamps. The pressures stay in ``[p_t, p_s]``: below tank pressure the oil cavitates and
releases air (and the anti-cavitation check valves of a real circuit refill the chamber from the
return line); above supply pressure the relief valves of the ports open. :func:`clamped_rate` holds
a pressure at its bound when the rate would push it out, which is those valves passing exactly the
excess flow. Oil passed that way leaves the mass balance, and the checks report it (the bench's
trajectories never reach the clamps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class FluidSpec:
    """The kernel record of the oil the chambers hold (``chamber.hpp``).

    Supply and tank pressures [Pa] and the bulk modulus [Pa].
    """

    supply_pressure: float
    tank_pressure: float
    bulk_modulus: float


def pressure_rate(
    bulk_modulus: float, volume: Vector, flow: Vector, volume_rate: Vector, leakage: Vector
) -> Vector:
    """``p' = beta / V (Q - V' - Q_leak)`` [Pa/s]. Shape (n,)."""
    return bulk_modulus / volume * (flow - volume_rate - leakage)


def clamped_rate(pressure: Vector, rate: Vector, low: float, high: float) -> Vector:
    """``rate`` [Pa/s] with zero where the pressure sits at a bound and the rate points out."""
    out = ((pressure <= low) & (rate < 0.0)) | ((pressure >= high) & (rate > 0.0))
    return np.where(out, 0.0, rate)


def stored_mass(density: float, bulk_modulus: float, volume: Vector, pressure: Vector) -> Vector:
    """The oil stored in the chambers [kg], ``rho_0 V exp(p / beta)``. Shape (n,)."""
    return density * volume * np.exp(pressure / bulk_modulus)
