"""One sample of a joint reference: q_d, q_d' and q_d'' at one time."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray


class ReferenceSample(NamedTuple):
    """Desired position [rad], velocity [rad/s] and acceleration [rad/s^2]. Each shape (n,)."""

    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
