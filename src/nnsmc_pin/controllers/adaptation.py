"""The NNSMC's weights, their admissible box, and the gradient adaptation law, eq. (24)-(39).

Notation per joint ``i`` (index dropped): ``e = q - q_d`` (eq. 7), ``s = lambda1 e + lambda2 e'``
(eq. 19), network output ``u = -k1 s - k2 tanh(s) - k3 K_o`` (eq. 22) and cost
``E = 1/2 (q_d - q)^2 = 1/2 e^2`` (eq. 24). With the plant sensitivity ``S = dq/dtau`` and
``dtau/du = 1`` (eq. 23), the true gradients are::

    dE/dk1 = e S (-s)               dE/dlambda1 = e S (du/ds) e
    dE/dk2 = e S (-tanh s)          dE/dlambda2 = e S (du/ds) e'
    dE/dk3 = e S (-K_o)             du/ds = -(k1 + k2 (1 - tanh^2 s))

and gradient *descent* ``w <- w - eta dE/dw`` gives exactly the final laws (35)-(39), except that
(37) drops ``K_o``; we keep it (it is 1 by default, so the two agree). The intermediate eq. (25)-(34)
print ``+ eta dE/dw`` and ``dE/dq = -e``: two sign slips that cancel. We use ``1 - tanh^2 s`` where
eq. (33)-(34) print ``4 e^(-2s) / (1 + e^(-2s))^2``, which overflows for ``s << 0``.

All five gradients are taken at the same (current) weights, a simultaneous step. The law
differentiates the network but does not own it: the network's structure, i.e. its bias input
``K_o`` (eq. 21), is the controller's, and it passes ``K_o`` to every step (``offset_input``),
default :data:`~nnsmc_pin.controllers.table2.TABLE2_OFFSET_INPUT`.

Which path the slope gradients follow (``gradient_path``, :data:`GRADIENT_PATHS`):

- ``"network"`` (the paper's eq. 33-34 and 38-39): through the network output ``u`` only, as in
  Figure 4. The model-based part of the torque is a feed-forward that is not differentiated,
  although it uses the current equivalent slope ``lambda_eqv = lambda1 / lambda2`` (eq. 41).
- ``"full"``: through both paths. The feed-forward ``tau_ff = C^ q_s' + G^ + M^ q_s''`` with
  ``q_s' = q_d' - lambda_eqv e`` and ``q_s'' = q_d'' - lambda_eqv e'`` adds, with
  ``f_i = dtau_ff_i/dlambda_eqv_i = -(C^_ii e_i + M^_ii e_i')`` (the *slope feed-forward*, which
  the controller computes from its nominal model)::

      dE/dlambda1 = e S (du/ds e  + f / lambda2)
      dE/dlambda2 = e S (du/ds e' - f lambda1 / lambda2^2)

  with the same diagonal sensitivity ``S``; the gains ``k`` have no second path. This is the
  gradient of the one-step cost the sensitivity models, ``1/2 (e_i + S_i (tau_i(w) - tau_i(w0)))^2``
  (checked by finite differences in ``tests/test_nnsmc.py``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import scalar_parameter
from nnsmc_pin.controllers.sliding_surface import sliding_surface, sliding_surface_gradient
from nnsmc_pin.controllers.table2 import TABLE2_OFFSET_INPUT
from nnsmc_pin.exceptions import ConfigurationError

Vector = NDArray[np.float64]
Block = NDArray[np.float64]

WEIGHT_NAMES = ("lambda1", "lambda2", "k1", "k2", "k3")
"""Row order of every (5, nv) weight block: slopes first, then output gains."""

GRADIENT_PATHS = ("network", "full")
"""Paths of the slope gradients: the network output only (eq. 33-34), or it and the feed-forward."""
DEFAULT_GRADIENT_PATH = "network"
"""The default path; README "Which gradient" gives the measurements behind the choice."""

ENCODER_COUNT = 2.0 * np.pi / 5000.0
"""One count of the paper's 5000-pulse encoders, Section 5 [rad]."""

GAIN_DEAD_ZONE = 0.5 * ENCODER_COUNT**2
"""Default epsilon_s [rad^2]: the gains adapt only while |e| exceeds one encoder count (our choice)."""
SLOPE_DEAD_ZONE = 0.5 * (2.0 * ENCODER_COUNT) ** 2
"""Default epsilon_e [rad^2]: the slopes adapt only while |e| exceeds two counts (our choice)."""

# Our choice of adaptation rates rho = eta * dt, one per row of WEIGHT_NAMES. Derivation: with the
# model sensitivity S = dt^2 / (2 M_ii) the per-step law eta e S phi (phi = -dtau/dw) is, per second,
# dw/dt = rho / (2 M_ii) e phi. We ask that at a reference state each weight, adapting alone, change
# the torque by tau_ref = K s_ref per T: rho = 2 M_ref tau_ref / (T e_ref phi_ref^2), with
# M_ref = 1 kg m^2, e_ref = 0.01 rad, lambda_ref = 10 1/s, s_ref = 0.1 rad/s, K = 12.5 N m s/rad
# (tau_ref = 1.25 N m), T = 1 s for the gains and 10 s for the slopes (the surface should move more
# slowly than the gains that drive the state onto it), phi_ref = (K e_ref, K s_ref, s_ref,
# tanh s_ref ~ s_ref, K_o = 1).
ADAPTATION_RATES = (1600.0, 16.0, 25000.0, 25000.0, 250.0)
"""Default ``rho = eta * dt`` for (lambda1, lambda2, k1, k2, k3); see :func:`default_learning_rates`."""


def default_learning_rates(dt: float, n: int) -> Block:
    """Our default per-step learning rates ``eta = rho / dt``. Shape (5, n).

    Scaling by ``1 / dt`` makes the adaptation rate per second independent of the control period
    when the sensitivity is the model's one-step ``dt^2 / 2 M^-1`` (which scales as ``dt^2``), so
    halving ``dt`` does not change the closed loop. The paper gives no values (its Remark 2).

    Args:
        dt: Control period [s].
        n: Number of joints.
    """
    return np.repeat(np.asarray(ADAPTATION_RATES)[:, None], n, axis=1) / dt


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


class DeadZones(NamedTuple):
    """Where the weights adapt this step (:meth:`AdaptationLaw.dead_zones`).

    Attributes:
        slopes: Joints whose ``lambda1, lambda2`` adapt (outside epsilon_e), or None for every
            joint. Shape (nv,), boolean.
        gains: Joints whose ``k1, k2, k3`` adapt (outside epsilon_s), or None for every joint.
    """

    slopes: NDArray[np.bool_] | None
    gains: NDArray[np.bool_] | None

    def block(self, n: int) -> NDArray[np.bool_]:
        """The gate of every weight, rows as in :data:`WEIGHT_NAMES`. Shape (5, n), boolean."""
        gate = np.empty((5, n), dtype=bool)
        gate[0:2] = True if self.slopes is None else self.slopes
        gate[2:] = True if self.gains is None else self.gains
        return gate


class AdaptationLaw(ABC):
    """What every adaptation law of the NNSMC weights shares: dead zones, box, gradient.

    Gains ``k`` adapt only on joints where ``E_i > epsilon_s``, slopes ``lambda`` only where
    ``E_i > epsilon_e`` (the dead zones of Section 3.2, :meth:`dead_zones`). After a step the
    weights are projected into the box. Subclasses choose the step along the descent direction
    of :func:`descent_step`; a law with memory (a gradient history) clears it in :meth:`reset`,
    which the controller calls from its own ``reset``.

    Args:
        gain_dead_zone: epsilon_s [rad^2], >= 0.
        slope_dead_zone: epsilon_e [rad^2], >= 0.
        box: Admissible weights.
        gradient_path: ``"network"`` (eq. 33-34: through ``u`` only) or ``"full"`` (also through
            the feed-forward's ``lambda_eqv``); see the module docstring.
    """

    def __init__(
        self,
        gain_dead_zone: float,
        slope_dead_zone: float,
        box: WeightBox,
        gradient_path: str = DEFAULT_GRADIENT_PATH,
    ):
        if gradient_path not in GRADIENT_PATHS:
            raise ConfigurationError(
                f"gradient_path must be one of {', '.join(map(repr, GRADIENT_PATHS))}, got "
                f"{gradient_path!r}."
            )
        self.gradient_path = gradient_path
        self.full_gradient = gradient_path == "full"
        """Whether the slope gradients include the feed-forward path; the controller then passes
        the slope feed-forward ``f`` to :meth:`step_in_place`."""
        meaning = "a threshold on E = e^2/2 [rad^2]"
        self.gain_dead_zone = scalar_parameter(gain_dead_zone, "gain_dead_zone", meaning, 0.0)
        self.slope_dead_zone = scalar_parameter(slope_dead_zone, "slope_dead_zone", meaning, 0.0)
        self.box = box
        # Eq. (24): E > eps  <=>  e^2 > 2 eps, compared on e^2 in the hot paths.
        self.gain_threshold = 2.0 * self.gain_dead_zone
        """epsilon_s as a bound on e^2 [rad^2]: the hot paths (and the kernel) compare e^2."""
        self.slope_threshold = 2.0 * self.slope_dead_zone
        """epsilon_e as a bound on e^2 [rad^2]."""
        self._lowest_threshold = min(self.gain_threshold, self.slope_threshold)
        self._highest_threshold = max(self.gain_threshold, self.slope_threshold)

    def reset(self) -> None:
        """Forget any history of the law; the weights themselves belong to the controller."""

    def gradient(
        self,
        weights: NNSMCWeights,
        e: Vector,
        edot: Vector,
        sensitivity: Vector,
        slope_feedforward: Vector | None = None,
        offset_input: float = TABLE2_OFFSET_INPUT,
    ) -> Block:
        """``dE_i/dw_i`` for every weight, along :attr:`gradient_path`. Shape (5, nv).

        The negative of :func:`descent_step` without learning rates or dead zones.

        Args:
            weights: Current weights.
            e: Tracking error ``q - q_d`` [rad]. Shape (nv,).
            edot: Its rate [rad/s]. Shape (nv,).
            sensitivity: Plant sensitivity ``dq_i/dtau_i`` [rad/(N m)]. Shape (nv,).
            slope_feedforward: ``f_i = dtau_ff_i/dlambda_eqv_i`` [N m s]. Shape (nv,). Required
                by the full gradient, ignored by the network one.
            offset_input: The network's bias input K_o of eq. (21) [-].

        Raises:
            ConfigurationError: The full gradient without ``slope_feedforward``.
        """
        step = descent_step(
            weights.values,
            e,
            edot,
            sensitivity,
            offset_input,
            slope_feedforward=require_feedforward(slope_feedforward) if self.full_gradient else None,
        )
        return np.negative(step, out=step)

    def dead_zones(self, e: Vector) -> DeadZones | None:
        """Where the weights adapt, outside the dead zones of Section 3.2: the one gate of both laws.

        Gains ``k`` adapt on joints where ``E_i = e_i^2/2 > epsilon_s``, slopes where
        ``E_i > epsilon_e`` (eq. 24), compared as ``e_i^2 > 2 epsilon`` (exact in floating point).

        Args:
            e: Tracking error ``q - q_d`` [rad]. Shape (nv,).

        Returns:
            None when every joint is inside both dead zones (nothing adapts), else the gates.
        """
        e_squared = e * e
        # Reductions on NumPy arrays are slow (~1.5 us); a short list is not.
        squares = e_squared.tolist()
        if max(squares) <= self._lowest_threshold:
            return None
        if min(squares) > self._highest_threshold:
            return DeadZones(None, None)  # every joint outside both: everything adapts
        return DeadZones(e_squared > self.slope_threshold, e_squared > self.gain_threshold)

    def active(self, e: Vector) -> NDArray[np.bool_]:
        """Which weights may adapt, outside the dead zones (:meth:`dead_zones`). Shape (5, nv)."""
        zones = self.dead_zones(e)
        return np.zeros((5, e.shape[0]), dtype=bool) if zones is None else zones.block(e.shape[0])

    def step(
        self,
        weights: NNSMCWeights,
        e: Vector,
        edot: Vector,
        sensitivity: Vector,
        slope_feedforward: Vector | None = None,
        offset_input: float = TABLE2_OFFSET_INPUT,
    ) -> NNSMCWeights:
        """The weights after one :meth:`step_in_place` on a copy; ``weights`` is unchanged."""
        values = weights.values.copy()
        self.step_in_place(values, e, edot, sensitivity, slope_feedforward, offset_input)
        return NNSMCWeights(values)

    @abstractmethod
    def step_in_place(
        self,
        values: Block,
        e: Vector,
        edot: Vector,
        sensitivity: Vector,
        slope_feedforward: Vector | None = None,
        offset_input: float = TABLE2_OFFSET_INPUT,
    ) -> bool:
        """One adaptation step on a (5, nv) weight block, in place.

        Args:
            values: The weights, rows as in :data:`WEIGHT_NAMES`; modified. Shape (5, nv).
            e: Tracking error ``q - q_d`` [rad]. Shape (nv,).
            edot: Its rate [rad/s]. Shape (nv,).
            sensitivity: Plant sensitivity ``dq_i/dtau_i`` [rad/(N m)]. Shape (nv,).
            slope_feedforward: ``dtau_ff_i/dlambda_eqv_i`` [N m s], for the full gradient.
                Shape (nv,).
            offset_input: The network's bias input K_o of eq. (21) [-]; the controller passes
                its own.

        Returns:
            False if every weight was inside its dead zone (nothing changed), True otherwise.
        """


class GradientAdaptation(AdaptationLaw):
    """One step of gradient descent on ``E_i = 1/2 e_i^2``, eq. (35)-(39), with dead zones and box.

    Args:
        learning_rates: Per-step ``eta`` for rows (lambda1, lambda2, k1, k2, k3), >= 0. Shape (5,)
            or (5, nv).
        gain_dead_zone: epsilon_s [rad^2], >= 0.
        slope_dead_zone: epsilon_e [rad^2], >= 0.
        box: Admissible weights.
        gradient_path: ``"network"`` (eq. 38-39) or ``"full"``; see the module docstring.
    """

    def __init__(
        self,
        learning_rates: ArrayLike,
        gain_dead_zone: float,
        slope_dead_zone: float,
        box: WeightBox,
        gradient_path: str = DEFAULT_GRADIENT_PATH,
    ):
        super().__init__(gain_dead_zone, slope_dead_zone, box, gradient_path)
        n = box.lower.shape[1]
        self.learning_rates = weight_block(learning_rates, "learning_rates", n)
        if np.any(self.learning_rates < 0.0):
            raise ConfigurationError(
                f"learning_rates must be finite and >= 0, got {self.learning_rates}."
            )
        self._step = np.empty((5, n))

    def __repr__(self) -> str:
        return (
            f"GradientAdaptation(learning_rates={self.learning_rates.tolist()}, "
            f"gain_dead_zone={self.gain_dead_zone:.3g}, slope_dead_zone={self.slope_dead_zone:.3g}, "
            f"gradient_path={self.gradient_path!r})"
        )

    def step_in_place(
        self,
        values: Block,
        e: Vector,
        edot: Vector,
        sensitivity: Vector,
        slope_feedforward: Vector | None = None,
        offset_input: float = TABLE2_OFFSET_INPUT,
    ) -> bool:
        """``w <- project(w - learning_rates * active(e) * gradient(w, e, edot, sensitivity))``.

        Eq. (35)-(39), in place: the controllers' hot path.

        Returns:
            False if every joint was inside both dead zones (nothing changed), True otherwise.

        Written for few NumPy calls on small vectors (each costs about 0.3 us, more than the
        arithmetic): the dead-zone gates multiply the two per-joint factors instead of the block,
        and there is no broadcasting over the block.
        """
        zones = self.dead_zones(e)
        if zones is None:
            return False  # every joint inside both dead zones: nothing adapts
        step = descent_step(
            values,
            e,
            edot,
            sensitivity,
            offset_input,
            self.learning_rates,
            slope_active=zones.slopes,
            gain_active=zones.gains,
            out=self._step,
            slope_feedforward=require_feedforward(slope_feedforward) if self.full_gradient else None,
        )
        values += step
        self.box.project(values)
        return True


def descent_step(
    values: NDArray[np.float64],
    e: NDArray[np.float64],
    edot: NDArray[np.float64],
    sensitivity: NDArray[np.float64],
    offset_input: float | NDArray[np.float64],
    learning_rates: NDArray[np.float64] | None = None,
    slope_active: NDArray[np.bool_] | None = None,
    gain_active: NDArray[np.bool_] | None = None,
    out: NDArray[np.float64] | None = None,
    slope_feedforward: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """The gradient step ``-eta dE/dw`` of the five weights, eq. (35)-(39): the one NNSMC gradient.

    Both adaptation laws step along it (:class:`GradientAdaptation` by ``eta``,
    :class:`~nnsmc_pin.controllers.learning_rate.NormalizedGradientAdaptation` normalized),
    :meth:`AdaptationLaw.gradient` is its negative without ``eta``, and the gradient study replays
    it (:mod:`nnsmc_pin.simulation.gradient_study`); the kernel's twin is ``descent_direction`` of
    ``adaptation.hpp``, the same operations in the same order.

    With ``g = e S`` and ``c = -du/ds = k1 + k2 (1 - tanh^2 s) > 0``: ``-dE/dk = g (s, tanh s, K_o)``
    and ``-dE/dlambda = g c (e, e')``. With ``slope_feedforward`` ``f`` (the full gradient) the
    slopes add ``p = g f / lambda2``: ``-dE/dlambda1 = g c e - p``, ``-dE/dlambda2 = g c e' +
    p lambda1 / lambda2``. Shape-agnostic: ``values`` of shape (5, n) with ``e`` of
    shape (n,) for one run, or (5, n, m) with (n, m) for m runs in lockstep.

    Args:
        values: Weights ``(lambda1, lambda2, k1, k2, k3)``.
        e: Tracking error [rad].
        edot: Error rate [rad/s].
        sensitivity: ``dq_i/dtau_i`` [rad/(N m)].
        offset_input: The bias input K_o.
        learning_rates: eta, same shape as ``values``, or None for the descent direction
            ``-dE/dw`` itself.
        slope_active: Where the slopes adapt (outside epsilon_e), or None for everywhere.
        gain_active: Where the gains adapt (outside epsilon_s), or None for everywhere.
        out: Array to write the step into, same shape as ``values``.
        slope_feedforward: ``dtau_ff_i/dlambda_eqv_i`` [N m s] for the full gradient, or None for
            the network path only (eq. 38-39).
    """
    s = sliding_surface(values[0], values[1], e, edot)  # Eq. (19)
    ds_dlambda1, ds_dlambda2 = sliding_surface_gradient(e, edot)
    tanh_s = np.tanh(s)
    g = e * sensitivity
    c = 1.0 - tanh_s * tanh_s
    c *= values[3]
    c += values[2]
    h = c * g
    path = None
    if slope_feedforward is not None:
        path = g * slope_feedforward
        path /= values[1]
    if slope_active is not None:
        h *= slope_active
        if path is not None:
            path *= slope_active
    if gain_active is not None:
        g *= gain_active
    step = np.empty_like(values) if out is None else out
    np.multiply(h, ds_dlambda1, out=step[0])  # Eq. (38)
    np.multiply(h, ds_dlambda2, out=step[1])  # Eq. (39)
    if path is not None:
        step[0] -= path  # Through the feed-forward's lambda_eqv, eq. (41)
        step[1] += path * (values[0] / values[1])
    np.multiply(g, s, out=step[2])  # Eq. (35)
    np.multiply(g, tanh_s, out=step[3])  # Eq. (36)
    np.multiply(g, offset_input, out=step[4])  # Eq. (37), with the K_o the paper drops
    if learning_rates is not None:
        step *= learning_rates
    return step


def require_feedforward(slope_feedforward: Vector | None) -> Vector:
    """``slope_feedforward`` itself; the full gradient cannot do without it.

    Raises:
        ConfigurationError: It is None.
    """
    if slope_feedforward is None:
        raise ConfigurationError(
            "The full gradient (gradient_path='full') needs slope_feedforward = "
            "dtau_ff/dlambda_eqv; the NNSMC controller computes it from its nominal model "
            "(ComputedTorque.slope_feedforward)."
        )
    return slope_feedforward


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
