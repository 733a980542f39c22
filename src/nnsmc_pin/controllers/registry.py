"""Controllers by their command-line name: ``pd``, ``pdg``, ``smc``, ``nnsmc``."""

from __future__ import annotations

from typing import Any

from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.controllers.pd import PDController, PDGravityController
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel

CONTROLLERS: dict[str, type[Controller]] = {
    cls.name: cls
    for cls in (PDController, PDGravityController, SlidingModeController, NeuralSlidingModeController)
}
"""Controller classes by name, in the order of the paper's comparison."""


def make_controller(name: str, robot: RobotModel, dt: float, **gains: Any) -> Controller:
    """Build a controller from its name.

    Args:
        name: One of ``pd``, ``pdg``, ``smc``, ``nnsmc``.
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
