"""Automatic learning rates for the NNSMC: normalized gradient steps, the paper's future work.

The paper sets its learning rates by trial and error (Remarks 2 and 4) and names automatic ones as
future work. The plain law (:class:`~nnsmc_pin.controllers.adaptation.GradientAdaptation`) steps
``w <- w - eta dE/dw``; the right ``eta`` depends on the scale of the gradient, which is the product
of the error, the plant sensitivity (``dt^2 / 2 M_ii`` or the finite-difference ratio, orders of
magnitude apart) and the network's features. :class:`NormalizedGradientAdaptation` removes that
scale with a per-weight RMS normalization (RMSprop; Tieleman and Hinton 2012, lecture 6.5 of
"Neural networks for machine learning"), and bounds the step as a trust region::

    g_k     = -dE/dw gated by the dead zones                       (eq. 35-39 without eta)
    r_k     = beta r_{k-1} + (1 - beta) g_k^2        (only where the weight is active)
    eta_k   = max_step / (sqrt(r_k) + epsilon)                      (the automatic learning rate)
    w_{k+1} = P(w_k + clip(eta_k g_k, -max_step, max_step))         (P: the weight box)

``max_step = fraction (upper - lower) dt``: a weight crosses at most ``fraction`` of its box per
second, whatever the gradient. The step direction is still the descent direction of eq. (35)-(39),
and it is proportional to the gradient relative to its recent RMS, so it shrinks as the error does.
Properties that hold by construction and are tested in ``tests/test_auto_learning_rate.py``:
``|w_{k+1} - w_k| <= max_step`` at every step, the weights stay in the box, nothing moves inside
the dead zones, and the step is invariant to any positive scaling of the sensitivity, so one set of
defaults serves the model-based and the finite-difference estimator alike.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.adaptation import (
    GAIN_DEAD_ZONE,
    SLOPE_DEAD_ZONE,
    AdaptationLaw,
    AdaptationSpec,
    NormalizedStepSpec,
)
from nnsmc_pin.controllers.base import scalar_parameter
from nnsmc_pin.controllers.gradient import DEFAULT_GRADIENT_PATH, descent_step, require_feedforward
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.controllers.sensitivity import PlantSensitivity
from nnsmc_pin.controllers.table2 import TABLE2_OFFSET_INPUT
from nnsmc_pin.controllers.weights import WeightBox, initial_weights, weight_block
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.validation import positive_time

Vector = NDArray[np.float64]
Block = NDArray[np.float64]

STEP_FRACTIONS = (0.05, 0.05, 0.5, 0.5, 0.5)
"""Default largest fraction of the box each weight may cross per second [1/s], rows as in
:data:`WEIGHT_NAMES`. The slopes move ten times more slowly than the gains, as in the plain law's
defaults (the surface should move more slowly than the gains that drive the state onto it). On
``paper-exp`` these give about the post-payload RMSE of the hand-set ``nnsmc`` rates; five times
smaller is three times worse, twice larger somewhat better (our measurement, not a tuning)."""
MEMORY = 1.0
"""Default time constant of the RMS average [s]."""


class NormalizedGradientAdaptation(AdaptationLaw):
    """RMS-normalized, trust-region gradient steps on the NNSMC weights; see the module docstring.

    Shares the dead zones, box and gradient of eq. (30)-(34) with the plain
    :class:`~nnsmc_pin.controllers.adaptation.GradientAdaptation` (its descent direction is
    :func:`~nnsmc_pin.controllers.gradient.descent_step`'s); only the step differs.

    Args:
        box: Admissible weights.
        dt: Control period [s], > 0.
        step_fractions: Largest fraction of the box width crossed per second [1/s], >= 0.
            Shape (5,) or (5, nv). Default :data:`STEP_FRACTIONS`.
        memory: Time constant of the RMS average [s], > 0; ``beta = exp(-dt / memory)``.
        gain_dead_zone: epsilon_s [rad^2], >= 0.
        slope_dead_zone: epsilon_e [rad^2], >= 0.
        epsilon: Added to the RMS to avoid 0/0 [unit of the gradient], > 0.
        gradient_path: ``"network"`` or ``"full"``, as for
            :class:`~nnsmc_pin.controllers.adaptation.GradientAdaptation`.
    """

    def __init__(
        self,
        box: WeightBox,
        dt: float,
        step_fractions: ArrayLike = STEP_FRACTIONS,
        memory: float = MEMORY,
        gain_dead_zone: float = GAIN_DEAD_ZONE,
        slope_dead_zone: float = SLOPE_DEAD_ZONE,
        epsilon: float = 1e-30,
        gradient_path: str = DEFAULT_GRADIENT_PATH,
    ):
        super().__init__(gain_dead_zone, slope_dead_zone, box, gradient_path)
        n = box.lower.shape[1]
        self.dt = positive_time(dt, "dt")
        self.memory = positive_time(memory, "memory")
        self.epsilon = scalar_parameter(
            epsilon, "epsilon", "added to the RMS gradient", 0.0, strict=True
        )
        fractions = weight_block(step_fractions, "step_fractions", n)
        if np.any(fractions < 0.0):
            raise ConfigurationError(
                f"step_fractions are fractions of the box per second [1/s] and must be >= 0, got "
                f"{fractions}."
            )
        self.step_fractions = fractions
        self.max_step = fractions * (box.upper - box.lower) * self.dt
        self.beta = float(np.exp(-self.dt / self.memory))
        """Forgetting factor of the mean square per step, ``exp(-dt / memory)``."""
        self._direction = np.empty((5, n))
        self.reset()

    def kernel_spec(self) -> AdaptationSpec:
        """What the kernel's ``learning_rate.hpp`` runs: the normalized law, its mean square included."""
        return AdaptationSpec(
            lower=self.box.lower,
            upper=self.box.upper,
            full_gradient=self.full_gradient,
            gain_threshold=self.gain_threshold,
            slope_threshold=self.slope_threshold,
            step=NormalizedStepSpec(
                beta=self.beta,
                epsilon=self.epsilon,
                max_step=self.max_step,
                mean_square=self.mean_square,
            ),
        )

    def __repr__(self) -> str:
        return (
            f"NormalizedGradientAdaptation(step_fractions={self.step_fractions[:, 0].tolist()}, "
            f"memory={self.memory}, gain_dead_zone={self.gain_dead_zone:.3g}, "
            f"slope_dead_zone={self.slope_dead_zone:.3g}, gradient_path={self.gradient_path!r})"
        )

    def reset(self) -> None:
        """Forget the gradient history."""
        self.mean_square = np.zeros_like(self.max_step)

    def effective_learning_rates(self) -> Block:
        """The current automatic ``eta = max_step / (sqrt(r) + epsilon)``. Shape (5, nv)."""
        return self.max_step / (np.sqrt(self.mean_square) + self.epsilon)

    def step_in_place(
        self,
        values: Block,
        e: Vector,
        edot: Vector,
        sensitivity: Vector,
        slope_feedforward: Vector | None = None,
        offset_input: float = TABLE2_OFFSET_INPUT,
    ) -> bool:
        """One normalized step on a (5, nv) weight block, in place.

        Returns:
            False if every weight was inside its dead zone (nothing changed), True otherwise.
        """
        zones = self.dead_zones(e)
        if zones is None:
            return False
        direction = descent_step(  # -dE/dw, zero inside the dead zones
            values,
            e,
            edot,
            sensitivity,
            offset_input,
            slope_active=zones.slopes,
            gain_active=zones.gains,
            out=self._direction,
            slope_feedforward=require_feedforward(slope_feedforward) if self.full_gradient else None,
        )
        np.copyto(
            self.mean_square,
            self.beta * self.mean_square + (1.0 - self.beta) * direction * direction,
            where=zones.block(e.shape[0]),
        )
        ratio = np.clip(direction / (np.sqrt(self.mean_square) + self.epsilon), -1.0, 1.0)
        values += self.max_step * ratio
        self.box.project(values)
        return True


def AutoLearningRateNNSMC(
    robot: RobotModel,
    dt: float,
    lambda1: ArrayLike | None = None,
    lambda2: ArrayLike | None = None,
    k1: ArrayLike | None = None,
    k2: ArrayLike | None = None,
    k3: ArrayLike | None = None,
    offset_input: float = TABLE2_OFFSET_INPUT,
    step_fractions: ArrayLike = STEP_FRACTIONS,
    memory: float = MEMORY,
    gain_dead_zone: float = GAIN_DEAD_ZONE,
    slope_dead_zone: float = SLOPE_DEAD_ZONE,
    box: WeightBox | None = None,
    sensitivity: PlantSensitivity | None = None,
    gradient_path: str = DEFAULT_GRADIENT_PATH,
) -> NeuralSlidingModeController:
    """The ``nnsmc_auto`` configuration: NNSMC whose learning rates adapt online.

    A :class:`~nnsmc_pin.controllers.nnsmc.NeuralSlidingModeController` named ``nnsmc_auto``,
    composed with a :class:`NormalizedGradientAdaptation` law: the same network, weights, dead
    zones, box and sensitivity; only the adaptation step differs. Instead of learning rates it
    takes how fast each weight may move.

    A function, named as the class it once was so that calls keep working; test a controller's
    configuration with ``controller.name == "nnsmc_auto"``, not ``isinstance``.

    Args:
        robot: Nominal model, eq. (2).
        dt: Control period [s].
        lambda1: Initial surface weight of ``e`` [1/s], as for
            :class:`~nnsmc_pin.controllers.nnsmc.NeuralSlidingModeController` (Table 2 default).
        lambda2: Initial surface weight of ``e'`` [-], likewise.
        k1: Initial linear gain [N m s/rad], likewise.
        k2: Initial tanh gain [N m], likewise.
        k3: Initial offset gain [N m], likewise.
        offset_input: The network's bias input K_o of eq. (21) [-], likewise.
        gain_dead_zone: epsilon_s [rad^2], likewise.
        slope_dead_zone: epsilon_e [rad^2], likewise.
        box: Admissible weights; default :meth:`WeightBox.around` the initial weights.
        sensitivity: Estimator of ``dq_i/dtau_i``; default the model's. The law's steps do not
            depend on its scale, so either serves with the same defaults.
        step_fractions: Largest fraction of the box crossed per second [1/s]. Shape (5,) or
            (5, nv). Default :data:`STEP_FRACTIONS`.
        memory: Time constant of the RMS normalization [s]. Default 1 s.
        gradient_path: ``"network"`` or ``"full"``; see :mod:`nnsmc_pin.controllers.adaptation`.

    Raises:
        ConfigurationError: A bad gain or law parameter.
    """
    # The law needs the box, which defaults to one around the initial weights.
    initial = initial_weights(robot.nv, lambda1, lambda2, k1, k2, k3)
    law = NormalizedGradientAdaptation(
        box or WeightBox.around(initial),
        dt,
        step_fractions,
        memory,
        gain_dead_zone,
        slope_dead_zone,
        gradient_path=gradient_path,
    )
    controller = NeuralSlidingModeController(
        robot,
        dt,
        lambda1,
        lambda2,
        k1,
        k2,
        k3,
        offset_input,
        sensitivity=sensitivity,
        adaptation=law,
    )
    controller.name = "nnsmc_auto"
    return controller
