"""Controllers: PD, PD with gravity compensation, SMC, NNSMC and baselines, one small interface.

Every controller has ``torque(t, q, v, ref)`` (pure), ``update(...)`` (one adaptation step),
``reset()`` and ``adapted_gains()``; see :mod:`nnsmc_pin.controllers.base`. Use
:func:`make_controller` to build one from its registered name (:data:`CONTROLLERS`, a
:class:`ControllerConfig` each; ``nnsmc``, ``nnsmc_fd`` and ``nnsmc_auto`` are configurations of
one :class:`NeuralSlidingModeController`).
"""

from nnsmc_pin.controllers.adaptation import AdaptationLaw, GradientAdaptation, default_learning_rates
from nnsmc_pin.controllers.adaptive_smc import AdaptiveSlidingModeController
from nnsmc_pin.controllers.base import Controller, gain_vector
from nnsmc_pin.controllers.computed_torque import ComputedTorque
from nnsmc_pin.controllers.finite_difference_nnsmc import FiniteDifferenceNNSMC
from nnsmc_pin.controllers.learning_rate import AutoLearningRateNNSMC, NormalizedGradientAdaptation
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.controllers.pd import PDController, PDGravityController
from nnsmc_pin.controllers.registry import (
    BASELINES,
    CONTROLLERS,
    PAPER_CONTROLLERS,
    ControllerConfig,
    controller_parameters,
    make_controller,
)
from nnsmc_pin.controllers.sensitivity import (
    FiniteDifferenceSensitivity,
    ModelSensitivity,
    PlantSensitivity,
)
from nnsmc_pin.controllers.sliding_surface import sliding_surface, sliding_surface_gradient
from nnsmc_pin.controllers.slotine_li import SlotineLiController
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.controllers.super_twisting import SuperTwistingController
from nnsmc_pin.controllers.weights import NNSMCWeights, WeightBox

__all__ = [
    "AdaptationLaw",
    "AdaptiveSlidingModeController",
    "AutoLearningRateNNSMC",
    "BASELINES",
    "CONTROLLERS",
    "ComputedTorque",
    "Controller",
    "ControllerConfig",
    "FiniteDifferenceNNSMC",
    "FiniteDifferenceSensitivity",
    "GradientAdaptation",
    "ModelSensitivity",
    "NNSMCWeights",
    "NeuralSlidingModeController",
    "NormalizedGradientAdaptation",
    "PAPER_CONTROLLERS",
    "PDController",
    "PDGravityController",
    "PlantSensitivity",
    "SlidingModeController",
    "SlotineLiController",
    "SuperTwistingController",
    "WeightBox",
    "controller_parameters",
    "default_learning_rates",
    "gain_vector",
    "make_controller",
    "sliding_surface",
    "sliding_surface_gradient",
]
