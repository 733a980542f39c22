"""The pressure sensors' noise: a counter-based Gaussian sequence both engines draw alike.

Sample ``k`` of sensor ``i`` (``2 n`` sensors, chambers a then b) is the standard normal
``z = sqrt(-2 ln u_1) cos(2 pi u_2)`` (Box and Muller 1958) of two uniforms from SplitMix64
(Steele, Lea and Flood 2014) at counters ``2 c`` and ``2 c + 1``, ``c = k 2 n + i``, offset by the
seed. No state is carried but the sample counter, so the kernel and the Python engine, and a run
resumed anywhere, draw the same numbers.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]

_MASK = (1 << 64) - 1
_GOLDEN = 0x9E3779B97F4A7C15


def splitmix64(value: int) -> int:
    """SplitMix64's output for state ``value`` (a 64-bit integer)."""
    z = (value + _GOLDEN) & _MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return z ^ (z >> 31)


def uniform(seed: int, counter: int) -> float:
    """A uniform number in (0, 1) for ``counter`` of stream ``seed``: 53 bits, never 0 or 1."""
    bits = splitmix64((seed * _GOLDEN + counter) & _MASK) >> 11
    return (bits + 0.5) * 2.0**-53


def standard_normal(seed: int, counter: int) -> float:
    """The Box-Muller normal of counters ``2 counter`` and ``2 counter + 1``."""
    u_1, u_2 = uniform(seed, 2 * counter), uniform(seed, 2 * counter + 1)
    return math.sqrt(-2.0 * math.log(u_1)) * math.cos(6.283185307179586 * u_2)


def pressure_noise(seed: int, sample: int, n: int, std: float) -> tuple[Vector, Vector]:
    """The noise [Pa] of the ``2 n`` pressure sensors at loop sample ``sample``: (a's, b's)."""
    values = np.array([std * standard_normal(seed, sample * 2 * n + i) for i in range(2 * n)])
    return values[:n], values[n:]
