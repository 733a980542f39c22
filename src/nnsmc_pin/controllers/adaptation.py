"""The NNSMC's adaptation laws: the gradient law of eq. (35)-(39), its defaults and its kernel record.

A law steps the weights along :func:`~.gradient.descent_step` outside the dead zones
(:meth:`AdaptationLaw.dead_zones`) and projects them into their box; :class:`GradientAdaptation`
scales the step by per-weight learning rates, the paper's law. The normalized law is in
:mod:`.learning_rate`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import scalar_parameter
from nnsmc_pin.controllers.gradient import (
    DEFAULT_GRADIENT_PATH,
    GRADIENT_PATHS,
    DeadZones,
    descent_step,
    require_feedforward,
)
from nnsmc_pin.controllers.table2 import TABLE2_OFFSET_INPUT
from nnsmc_pin.controllers.weights import NNSMCWeights, WeightBox, weight_block
from nnsmc_pin.exceptions import ConfigurationError

Vector = NDArray[np.float64]
Block = NDArray[np.float64]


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


@dataclass(frozen=True)
class GradientStepSpec:
    """The step of :class:`GradientAdaptation` (``adaptation.hpp``): eta, shape (5, nv)."""

    learning_rates: Vector


@dataclass(frozen=True)
class NormalizedStepSpec:
    """The step of :class:`~.learning_rate.NormalizedGradientAdaptation` (``learning_rate.hpp``).

    ``max_step`` and the mean square at the start of the run have shape (5, nv).
    """

    beta: float
    epsilon: float
    max_step: Vector
    mean_square: Vector


@dataclass(frozen=True)
class AdaptationSpec:
    """The kernel record of an NNSMC adaptation law (``adaptation.hpp``, ``learning_rate.hpp``).

    What the built-in laws share, and ``step``, the record of the law's own step (the closed set
    ``AdaptationStep``). The dead zones cross as thresholds on ``e^2`` (``2 epsilon`` [rad^2]);
    the weight box ``lower``, ``upper`` has shape (5, nv).
    """

    lower: Vector
    upper: Vector
    full_gradient: bool
    gain_threshold: float
    slope_threshold: float
    step: GradientStepSpec | NormalizedStepSpec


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

    def kernel_spec(self) -> AdaptationSpec:
        """What the kernel's ``adaptation.hpp`` runs: the gradient law (:mod:`nnsmc_pin.boundary`)."""
        return AdaptationSpec(
            lower=self.box.lower,
            upper=self.box.upper,
            full_gradient=self.full_gradient,
            gain_threshold=self.gain_threshold,
            slope_threshold=self.slope_threshold,
            step=GradientStepSpec(learning_rates=self.learning_rates),
        )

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
