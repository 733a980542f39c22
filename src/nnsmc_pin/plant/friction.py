"""Joint friction ``tau_f = f1 qdot + f2 sign(qdot)`` (Table 2, "Disturbance"), which ``aba`` ignores."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.validation import finite_array

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class JointFriction:
    """Viscous plus Coulomb joint friction, ``tau_f = f1 qdot + f2 sign(qdot)``.

    Attributes:
        viscous: f1 [N m s/rad], >= 0. Shape (nv,).
        coulomb: f2 [N m], >= 0. Shape (nv,).
    """

    viscous: Vector
    coulomb: Vector

    def __post_init__(self) -> None:
        viscous = finite_array(self.viscous, "viscous friction").astype(float).reshape(-1)
        coulomb = finite_array(self.coulomb, "coulomb friction").astype(float).reshape(-1)
        if viscous.shape != coulomb.shape:
            raise ConfigurationError(
                f"Viscous and Coulomb friction need one entry per joint each, got shapes "
                f"{viscous.shape} and {coulomb.shape}."
            )
        if np.any(viscous < 0.0) or np.any(coulomb < 0.0):
            raise ConfigurationError(
                f"Friction coefficients must be >= 0, got viscous={viscous}, coulomb={coulomb}."
            )
        object.__setattr__(self, "viscous", viscous)
        object.__setattr__(self, "coulomb", coulomb)

    @classmethod
    def none(cls, nv: int) -> JointFriction:
        """No friction on ``nv`` joints."""
        return cls(np.zeros(nv), np.zeros(nv))

    def torque(self, v: ArrayLike, sign: Vector | None = None) -> Vector:
        """Friction torque [N m] opposing the joint velocity ``v`` [rad/s], sign(0) = 0. Shape (nv,).

        ``sign`` replaces ``sign(v)`` in the Coulomb term when given (a Jacobian with the sign
        held, :mod:`~nnsmc_pin.plant.rosenbrock`). The kernel's ``plant.hpp`` computes the same.
        """
        v = np.asarray(v, dtype=float)
        return self.viscous * v + self.coulomb * (np.sign(v) if sign is None else sign)

    def kernel_spec(self) -> JointFriction:
        """What the kernel's ``plant.hpp`` subtracts: this record itself."""
        return self
