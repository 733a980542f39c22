"""The ``nnsmc_fd`` configuration: the NNSMC with the paper's finite-difference sensitivity.

The sensitivity is the ratio ``Delta q / Delta tau``
(:class:`~nnsmc_pin.controllers.sensitivity.FiniteDifferenceSensitivity`), and the learning rates
are rescaled for it (:func:`finite_difference_learning_rates`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.adaptation import GAIN_DEAD_ZONE, SLOPE_DEAD_ZONE, default_learning_rates
from nnsmc_pin.controllers.gradient import DEFAULT_GRADIENT_PATH
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.controllers.sensitivity import (
    FiniteDifferenceSensitivity,
    PlantSensitivity,
)
from nnsmc_pin.controllers.table2 import (
    TABLE2_OFFSET_INPUT,
)
from nnsmc_pin.controllers.weights import WeightBox
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.validation import positive_time

Vector = NDArray[np.float64]


FINITE_DIFFERENCE_REFERENCE_INERTIA = 1.0
"""M_ref [kg m^2] of :func:`finite_difference_learning_rates`."""


def finite_difference_learning_rates(dt: float, n: int, bound: float) -> NDArray[np.float64]:
    """Default learning rates for the finite-difference sensitivity. Shape (5, n).

    :func:`default_learning_rates` assume the model's ``S = dt^2 / (2 M_ii)``. The ratio
    ``Delta q / Delta tau`` does not scale with ``dt^2`` and is clipped to ``[0, bound]``, so we
    rescale by ``dt^2 / (2 M_ref bound)``: at its largest, ``S = bound``, the finite-difference law
    then adapts as the model-based one does on a joint of inertia ``M_ref = 1 kg m^2``, and its rate
    per second does not depend on ``dt``. On ``paper-exp`` its median estimate is about 460 times
    the model's on joint 1, 1/60 on joint 2 and 2 times on joint 3, so no single factor matches the
    model-based law on every joint.

    Args:
        dt: Control period [s].
        n: Number of joints.
        bound: Upper clip of the finite-difference estimate [rad/(N m)].
    """
    scale = 0.5 * dt**2 / (FINITE_DIFFERENCE_REFERENCE_INERTIA * bound)
    return default_learning_rates(dt, n) * scale


def FiniteDifferenceNNSMC(
    robot: RobotModel,
    dt: float,
    lambda1: ArrayLike | None = None,
    lambda2: ArrayLike | None = None,
    k1: ArrayLike | None = None,
    k2: ArrayLike | None = None,
    k3: ArrayLike | None = None,
    offset_input: float = TABLE2_OFFSET_INPUT,
    learning_rates: ArrayLike | None = None,
    gain_dead_zone: float = GAIN_DEAD_ZONE,
    slope_dead_zone: float = SLOPE_DEAD_ZONE,
    box: WeightBox | None = None,
    sensitivity: PlantSensitivity | None = None,
    gradient_path: str = DEFAULT_GRADIENT_PATH,
) -> NeuralSlidingModeController:
    """The ``nnsmc_fd`` configuration: NNSMC with the paper's sensitivity ``Delta q_i / Delta tau_i``.

    A :class:`NeuralSlidingModeController` named ``nnsmc_fd``, composed with a
    :class:`~nnsmc_pin.controllers.sensitivity.FiniteDifferenceSensitivity` and, unless given,
    the learning rates of :func:`finite_difference_learning_rates`. Registered to show next to the
    model-based ``nnsmc``. Arguments as for :class:`NeuralSlidingModeController`.

    A function, named as the class it once was so that calls keep working; test a controller's
    configuration with ``controller.name == "nnsmc_fd"``, not ``isinstance``.

    Raises:
        ConfigurationError: A bad gain, or no learning rates for a sensitivity without a
            ``bound`` to scale the default ones by.
    """
    sensitivity = sensitivity or FiniteDifferenceSensitivity(robot.nv)
    if learning_rates is None:
        dt = positive_time(dt, "dt")  # the default rates need it
        bound = getattr(sensitivity, "bound", None)
        if bound is None:
            raise ConfigurationError(
                f"Pass learning_rates for sensitivity {sensitivity!r}: the default rates of "
                "nnsmc_fd are scaled by the bound of a FiniteDifferenceSensitivity."
            )
        learning_rates = finite_difference_learning_rates(dt, robot.nv, bound)
    controller = NeuralSlidingModeController(
        robot,
        dt,
        lambda1,
        lambda2,
        k1,
        k2,
        k3,
        offset_input,
        learning_rates,
        gain_dead_zone,
        slope_dead_zone,
        box,
        sensitivity,
        gradient_path=gradient_path,
    )
    controller.name = "nnsmc_fd"
    return controller
