"""The NNSMC's five weights per joint (lambda1, lambda2, k1, k2, k3) and their admissible box.

The weights are the controller's explicit state (STYLE.md); :class:`WeightBox` is the projection
that keeps them admissible after each adaptation step (:mod:`.adaptation`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import gain_vector
from nnsmc_pin.controllers.table2 import (
    TABLE2_LAMBDA2,
    TABLE2_OFFSET_GAIN,
    TABLE2_ROBUST_GAIN,
    TABLE2_SLOPE,
    TABLE2_SWITCHING_GAIN,
    table2_gain,
)
from nnsmc_pin.exceptions import ConfigurationError

Vector = NDArray[np.float64]
Block = NDArray[np.float64]


WEIGHT_NAMES = ("lambda1", "lambda2", "k1", "k2", "k3")
"""Row order of every (5, nv) weight block: slopes first, then output gains."""


@dataclass
class NNSMCWeights:
    """The NNSMC's online-adapted weights: explicit controller state.

    Attributes:
        values: Rows ``lambda1`` [1/s], ``lambda2`` [-], ``k1`` [N m s/rad], ``k2`` [N m],
            ``k3`` [N m per unit of K_o], in the order of :data:`WEIGHT_NAMES`. Shape (5, nv).
    """

    values: Block

    @classmethod
    def from_gains(
        cls, lambda1: Vector, lambda2: Vector, k1: Vector, k2: Vector, k3: Vector
    ) -> NNSMCWeights:
        """Stack five per-joint weights, each of shape (nv,)."""
        return cls(np.array([lambda1, lambda2, k1, k2, k3], dtype=float))

    @property
    def lambda1(self) -> Vector:
        """Surface weight of the error [1/s]. Shape (nv,)."""
        return self.values[0]

    @property
    def lambda2(self) -> Vector:
        """Surface weight of the error rate [-]. Shape (nv,)."""
        return self.values[1]

    @property
    def k1(self) -> Vector:
        """Linear reaching gain, the adapted K [N m s/rad]. Shape (nv,)."""
        return self.values[2]

    @property
    def k2(self) -> Vector:
        """Gain of tanh(s), the adapted alpha [N m]. Shape (nv,)."""
        return self.values[3]

    @property
    def k3(self) -> Vector:
        """Offset gain on the bias input K_o [N m]. Shape (nv,)."""
        return self.values[4]

    @property
    def lambda_eqv(self) -> Vector:
        """Equivalent slope ``lambda1 / lambda2`` [1/s], eq. (41). Shape (nv,)."""
        return self.values[0] / self.values[1]

    def copy(self) -> NNSMCWeights:
        """An independent copy."""
        return NNSMCWeights(self.values.copy())

    def as_dict(self) -> dict[str, Vector]:
        """Copies of the five weights and ``lambda_eqv``, by name, each of shape (nv,)."""
        block = self.values.copy()  # one copy; the rows are views of it
        gains = {name: block[row] for row, name in enumerate(WEIGHT_NAMES)}
        gains["lambda_eqv"] = self.lambda_eqv  # a new array
        return gains


@dataclass(frozen=True)
class WeightBox:
    """Admissible box ``lower <= w <= upper`` of the weights, Section 3.3.

    ``lower`` of ``lambda2`` must be positive: then ``lambda_eqv = lambda1 / lambda2`` stays in
    ``[lambda1_min / lambda2_max, lambda1_max / lambda2_min]``, positive and bounded, as Section 3.3
    requires. The gains ``k`` are kept ``>= 0`` ("k_ij is positive", eq. 22).

    Attributes:
        lower: Lower bounds, rows as in :data:`WEIGHT_NAMES`. Shape (5, nv).
        upper: Upper bounds. Shape (5, nv).
    """

    lower: Block
    upper: Block

    def __post_init__(self) -> None:
        lower = np.array(self.lower, dtype=float)
        upper = np.array(self.upper, dtype=float)
        if lower.ndim != 2 or lower.shape[0] != 5 or upper.shape != lower.shape:
            raise ConfigurationError(
                f"Weight bounds must both have shape (5, nv) (rows {WEIGHT_NAMES}), got "
                f"{lower.shape} and {upper.shape}."
            )
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            raise ConfigurationError(f"Weight bounds must be finite, got {lower} and {upper}.")
        if np.any(lower > upper):
            raise ConfigurationError(f"Weight bounds need lower <= upper, got {lower} and {upper}.")
        if np.any(lower[0:2] <= 0.0):
            raise ConfigurationError(
                "Lower bounds of lambda1 and lambda2 must be > 0, so that lambda_eqv = "
                f"lambda1/lambda2 stays positive and bounded (Section 3.3); got {lower[0:2]}."
            )
        if np.any(lower[2:] < 0.0):
            raise ConfigurationError(f"Lower bounds of k1, k2, k3 must be >= 0, got {lower[2:]}.")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    @classmethod
    def around(cls, weights: NNSMCWeights) -> WeightBox:
        """Our default box around design weights ``w0``.

        ``lambda1`` in ``[w0/2, 5 w0]``, ``lambda2`` in ``[w0/2, 2 w0]`` (so ``lambda_eqv`` stays
        within a factor 10 of its design value), ``k1`` in ``[0, 5 w0]``, and ``k2``, ``k3`` in
        ``[0, k1_0 * 1 rad/s]``: the tanh and offset terms may supply at most the torque the design
        linear term gives at ``|s| = 1 rad/s``. The factors are our choice; the paper gives none.
        """
        w0 = weights.values
        lower = np.zeros_like(w0)
        upper = np.empty_like(w0)
        lower[0:2] = 0.5 * w0[0:2]
        upper[0] = 5.0 * w0[0]
        upper[1] = 2.0 * w0[1]
        upper[2] = 5.0 * w0[2]
        upper[3] = np.maximum(w0[2], w0[3])
        upper[4] = np.maximum(w0[2], w0[4])
        return cls(lower, upper)

    def contains(self, weights: NNSMCWeights) -> bool:
        """Whether every weight lies in the box."""
        w = weights.values
        return bool(np.all(w >= self.lower) and np.all(w <= self.upper))

    def project(self, values: Block) -> Block:
        """Clip a (5, nv) block into the box, in place, and return it."""
        # np.maximum and np.minimum: a third of np.clip's overhead, in the adaptation hot path.
        np.maximum(values, self.lower, out=values)
        np.minimum(values, self.upper, out=values)
        return values


def weight_block(value: ArrayLike, name: str, n: int) -> Block:
    """A per-weight parameter as a finite (5, n) block; shape (5,) applies to every joint.

    Raises:
        ConfigurationError: Not numeric, not finite, or of another shape.
    """
    try:
        block = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise ConfigurationError(
            f"{name} must be numeric, one row per weight {WEIGHT_NAMES}, got {value!r}."
        ) from e
    if block.shape == (5,):
        block = np.repeat(block[:, None], n, axis=1)
    if block.shape != (5, n):
        raise ConfigurationError(
            f"{name} must have shape (5,) or (5, {n}) (rows {WEIGHT_NAMES}), got shape {block.shape}."
        )
    if not np.all(np.isfinite(block)):
        raise ConfigurationError(f"{name} must be finite, got {block}.")
    return block


def initial_weights(
    n: int,
    lambda1: ArrayLike | None = None,
    lambda2: ArrayLike | None = None,
    k1: ArrayLike | None = None,
    k2: ArrayLike | None = None,
    k3: ArrayLike | None = None,
) -> NNSMCWeights:
    """Validated initial NNSMC weights of ``n`` joints; None selects the Table 2 value.

    Raises:
        ConfigurationError: A weight of the wrong shape, non-finite, negative, or a zero slope.
    """
    return NNSMCWeights.from_gains(
        gain_vector(table2_gain(lambda1, TABLE2_SLOPE, "lambda1", n), "lambda1", n),
        gain_vector(table2_gain(lambda2, TABLE2_LAMBDA2, "lambda2", n), "lambda2", n),
        gain_vector(table2_gain(k1, TABLE2_ROBUST_GAIN, "k1", n), "k1", n, allow_zero=True),
        gain_vector(table2_gain(k2, TABLE2_SWITCHING_GAIN, "k2", n), "k2", n, allow_zero=True),
        gain_vector(table2_gain(k3, TABLE2_OFFSET_GAIN, "k3", n), "k3", n, allow_zero=True),
    )
