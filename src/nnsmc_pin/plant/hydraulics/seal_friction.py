"""Seal friction of the cylinder's and the vane drives' seals: Stribeck, pressure dependent.

The seals of a hydraulic actuator press on their running surface with a force that grows with
the chamber pressures, so their friction does too (Jelali and Kroll 2003; the Stribeck curve and
its parameters after Armstrong-Helouvry, Dupont and Canudas de Wit 1994). Per actuator, in its
own coordinate ``y`` (piston [m] or vane [rad])::

    F_seal = s(y') [F_c + k_p max(p_a + p_b, 0) + (F_s - F_c) exp(-(y' / v_s)^2)] + b y'
    s(y')  = tanh(y' / v_eps)

with the Coulomb force ``F_c``, the breakaway force ``F_s >= F_c``, the pressure coefficient
``k_p``, the Stribeck velocity ``v_s``, the viscous coefficient ``b``, and the sign smoothed over
``v_eps`` so the right-hand side stays continuous for RK4 (a smoothed sign cannot stick: at rest
the force is zero, and a load below breakaway creeps at about ``v_eps F / F_s``). The bracket is
never negative (all coefficients >= 0; gauge pressures below zero add no normal force), so
``F_seal y' >= 0``: the seals only dissipate. The force opposes the motion, and the actuator
delivers ``J (F_h - F_seal + F_stop)`` (eq. 5).

Zero coefficients (the default: the paper gives no seal data) give ``F_seal = 0`` exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


class SealFrictionArrays(NamedTuple):
    """The seals' coefficients over the joints, each shape (n,).

    The kernel record of ``hydraulics/seal_friction.hpp``.

    Attributes:
        coulomb: ``F_c`` [N or N m].
        breakaway: ``F_s`` [N or N m].
        pressure_coefficient: ``k_p`` [N/Pa or N m/Pa].
        viscous: ``b`` [N s/m or N m s/rad].
        stribeck_velocity: ``v_s`` [m/s or rad/s].
        smoothing_velocity: ``v_eps`` [m/s or rad/s].
    """

    coulomb: Vector
    breakaway: Vector
    pressure_coefficient: Vector
    viscous: Vector
    stribeck_velocity: Vector
    smoothing_velocity: Vector


def seal_friction_force(seals: SealFrictionArrays, ydot: Vector, p_a: Vector, p_b: Vector) -> Vector:
    """``F_seal`` [N or N m] of every actuator, see the module docstring. Shape (n,)."""
    normal = seals.coulomb + seals.pressure_coefficient * np.maximum(p_a + p_b, 0.0)
    ratio = ydot / seals.stribeck_velocity
    stribeck = (seals.breakaway - seals.coulomb) * _libm(math.exp, -(ratio * ratio))
    sign = _libm(math.tanh, ydot / seals.smoothing_velocity)
    return sign * (normal + stribeck) + seals.viscous * ydot


def _libm(function: Callable[[float], float], values: Vector) -> Vector:
    """``function`` of each value by the C library, as the kernel's ``std::`` call.

    numpy's own vectorized ``exp`` and ``tanh`` may differ from it in the last bit, which the closed
    loop amplifies.
    """
    return np.array([function(value) for value in np.asarray(values, dtype=float).tolist()])
