"""The chambers' port valves: a relief valve to tank and an anti-cavitation check valve from tank.

Each is the static characteristic of a direct-acting poppet valve, linear above its cracking
pressure (Merritt 1967, sec. 5.3; the usual datasheet curve of flow against pressure): closed below
cracking, the rated flow at cracking plus the override. Per chamber at gauge pressure ``p``::

    Q_relief = Q_r max(p - p_r, 0) / dp_r                (out of the chamber, to tank)
    Q_check  = Q_c max(p_t - p_c - p, 0) / dp_c          (into the chamber, from tank)

The relief valves bound what a load can do to a closed chamber (without them, the arm pressing on
a centred valve compresses its oil without limit); the check valves refill a chamber that the
load expands faster than the servo valve fills it, before its pressure reaches the vapour
pressure. The poppets' dynamics are left out: they are faster than the chambers' (a few ms).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.plant.hydraulics.parameters import PortValveParameters

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class PortValveSpec:
    """The kernel record of the port valves (``port_valves.hpp``).

    Relief cracking pressure [Pa] and slope [m^3/(s Pa)], check-valve opening pressure below tank
    [Pa] and slope [m^3/(s Pa)].
    """

    relief_pressure: float
    relief_slope: float
    check_cracking: float
    check_slope: float


def port_valve_spec(parameters: PortValveParameters) -> PortValveSpec:
    """The slopes ``Q / dp`` of the parameters' rated points."""
    p = parameters
    return PortValveSpec(
        relief_pressure=p.relief_pressure,
        relief_slope=p.relief_flow / p.relief_override,
        check_cracking=p.check_cracking,
        check_slope=p.check_flow / p.check_override,
    )


def relief_flow(spec: PortValveSpec, p: Vector) -> Vector:
    """``Q_relief`` [m^3/s] out of chambers at gauge pressure ``p`` [Pa]. Shape of ``p``."""
    return spec.relief_slope * np.maximum(p - spec.relief_pressure, 0.0)


def check_flow(spec: PortValveSpec, p: Vector, tank_pressure: float) -> Vector:
    """``Q_check`` [m^3/s] into chambers at gauge pressure ``p`` [Pa] from the tank line."""
    return spec.check_slope * np.maximum(tank_pressure - spec.check_cracking - p, 0.0)
