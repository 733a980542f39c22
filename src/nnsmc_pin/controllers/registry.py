"""Controllers by their command-line name: the paper's four first, then the baselines."""

from __future__ import annotations

from typing import Any

from nnsmc_pin.controllers.adaptive_smc import AdaptiveSlidingModeController
from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.learning_rate import AutoLearningRateNNSMC
from nnsmc_pin.controllers.nnsmc import FiniteDifferenceNNSMC, NeuralSlidingModeController
from nnsmc_pin.controllers.pd import PDController, PDGravityController
from nnsmc_pin.controllers.slotine_li import SlotineLiController
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel

CONTROLLERS: dict[str, type[Controller]] = {
    cls.name: cls
    for cls in (
        PDController,
        PDGravityController,
        SlidingModeController,
        NeuralSlidingModeController,
        SlotineLiController,
        AdaptiveSlidingModeController,
        FiniteDifferenceNNSMC,
        AutoLearningRateNNSMC,
    )
}
"""Controller classes by name: the paper's comparison first, then :data:`BASELINES`."""

PAPER_CONTROLLERS: tuple[str, ...] = ("pd", "pdg", "smc", "nnsmc")
"""The paper's comparison (PD, SMC, NNSMC), plus PD with gravity compensation."""

BASELINES: tuple[str, ...] = ("slotine_li", "asmc", "nnsmc_fd", "nnsmc_auto")
"""Beyond the paper: Slotine-Li adaptive computed torque, adaptive-gain SMC, NNSMC with the
finite-difference sensitivity, and NNSMC with automatic learning rates."""


def make_controller(name: str, robot: RobotModel, dt: float, **gains: Any) -> Controller:
    """Build a controller from its name.

    Args:
        name: One of :data:`CONTROLLERS`, e.g. ``nnsmc`` or ``slotine_li``.
        robot: Nominal model.
        dt: Control period [s].
        **gains: Keyword arguments of the controller's constructor (Table 2 defaults otherwise).

    Raises:
        ConfigurationError: Unknown name, or a bad gain.
    """
    try:
        cls = CONTROLLERS[name]
    except KeyError:
        raise ConfigurationError(
            f"Unknown controller {name!r}. Choose one of {', '.join(CONTROLLERS)}."
        ) from None
    try:
        return cls(robot, dt, **gains)
    except TypeError as e:
        raise ConfigurationError(f"Bad parameters for controller {name!r}: {e}.") from e
