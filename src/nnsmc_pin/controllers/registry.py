"""Controllers by their registered name: the paper's four first, then the baselines.

A name is a *configuration*: a controller class and the defaults it is built with. Most classes are
registered once under their own name; the NNSMC is one class registered three times, ``nnsmc``
(model sensitivity, gradient law), ``nnsmc_fd`` (the paper's finite-difference sensitivity) and
``nnsmc_auto`` (the normalized law), each instance carrying its configuration's ``name``. The names
are the command line's, the scenario files' ``[controllers.NAME]`` tables' and the results'
``controller``.
"""

from __future__ import annotations

import inspect
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from nnsmc_pin.controllers.adaptive_smc import AdaptiveSlidingModeController
from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.finite_difference_nnsmc import FiniteDifferenceNNSMC
from nnsmc_pin.controllers.learning_rate import AutoLearningRateNNSMC
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.controllers.pd import PDController, PDGravityController
from nnsmc_pin.controllers.slotine_li import SlotineLiController
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.controllers.super_twisting import SuperTwistingController
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import RobotModel


@dataclass(frozen=True)
class ControllerConfig:
    """A registered controller: its name and how it is built.

    Calling the configuration builds the controller, ``config(robot, dt, **gains)``, and
    ``inspect.signature(config)`` is the builder's, so its keyword arguments are the gains a
    scenario table may set (:attr:`parameters`).

    Attributes:
        name: The registered name, e.g. ``nnsmc_fd``; the built controller's ``name``.
        build: ``build(robot, dt, **gains) -> Controller``: a controller class, or a function that
            composes one with its configuration's defaults.
        summary: What the configuration is, in one line.
    """

    name: str
    build: Callable[..., Controller]
    summary: str

    def __call__(self, robot: RobotModel, dt: float, **gains: Any) -> Controller:
        """Build the controller; ``gains`` are :attr:`parameters` (Table 2 defaults otherwise).

        Raises:
            ConfigurationError: A bad gain.
            TypeError: An unknown gain (:func:`make_controller` turns it into a
                ConfigurationError).
        """
        return self.build(robot, dt, **gains)

    @property
    def __signature__(self) -> inspect.Signature:
        """The builder's signature, for :func:`inspect.signature` of the configuration."""
        return inspect.signature(self.build)

    @property
    def controller_class(self) -> type[Controller]:
        """The class the configuration builds.

        :attr:`build` itself, or the class its return annotation names
        (``FiniteDifferenceNNSMC(...) -> NeuralSlidingModeController``).

        Raises:
            ConfigurationError: A builder that is neither a Controller class nor annotated to
                return one.
        """
        if isinstance(self.build, type):
            return self.build
        built = typing.get_type_hints(self.build).get("return")
        if not (isinstance(built, type) and issubclass(built, Controller)):
            raise ConfigurationError(
                f"Controller {self.name!r}: its builder {self.build.__qualname__} must be a "
                f"Controller class or a function annotated to return one, got {built!r}."
            )
        return built

    @property
    def gain_bounds(self) -> dict[str, str]:
        """The built class's per-joint gains and their bounds (:attr:`Controller.gain_bounds`)."""
        return dict(self.controller_class.gain_bounds)

    @property
    def parameters(self) -> tuple[str, ...]:
        """The builder's keyword arguments after ``robot`` and ``dt``: the gains, by name."""
        return tuple(
            parameter.name
            for parameter in inspect.signature(self.build).parameters.values()
            if parameter.name not in ("robot", "dt")
            and parameter.kind
            in (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
        )


CONTROLLERS: dict[str, ControllerConfig] = {
    config.name: config
    for config in (
        ControllerConfig("pd", PDController, "Table 2's PD"),
        ControllerConfig("pdg", PDGravityController, "Table 2's PD with gravity compensation"),
        ControllerConfig("smc", SlidingModeController, "sliding mode control, eq. (14)"),
        ControllerConfig(
            "nnsmc",
            NeuralSlidingModeController,
            "NNSMC, Sections 3.2-3.3: model sensitivity and gradient law, eq. (35)-(39)",
        ),
        ControllerConfig(
            "slotine_li", SlotineLiController, "Slotine-Li adaptive computed torque (1987)"
        ),
        ControllerConfig("asmc", AdaptiveSlidingModeController, "SMC with an adapted switching gain"),
        ControllerConfig(
            "nnsmc_fd",
            FiniteDifferenceNNSMC,
            "NNSMC with the paper's finite-difference sensitivity Delta q / Delta tau",
        ),
        ControllerConfig(
            "nnsmc_auto",
            AutoLearningRateNNSMC,
            "NNSMC with automatic learning rates (RMS-normalized, trust-region steps)",
        ),
        ControllerConfig(
            "super_twisting",
            SuperTwistingController,
            "super-twisting SMC (Levant 1993) on eq. (14)'s computed torque",
        ),
    )
}
"""Controller configurations by name: the paper's comparison first, then :data:`BASELINES`."""

PAPER_CONTROLLERS: tuple[str, ...] = ("pd", "pdg", "smc", "nnsmc")
"""The paper's comparison (PD, SMC, NNSMC), plus PD with gravity compensation."""

BASELINES: tuple[str, ...] = ("slotine_li", "asmc", "nnsmc_fd", "nnsmc_auto", "super_twisting")
"""Beyond the paper: Slotine-Li adaptive computed torque, adaptive-gain SMC, NNSMC with the
finite-difference sensitivity, NNSMC with automatic learning rates, and super-twisting SMC."""


def controller_config(name: str) -> ControllerConfig:
    """The registered configuration ``name``.

    Raises:
        ConfigurationError: Unknown name.
    """
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise ConfigurationError(
            f"Unknown controller {name!r}. Choose one of {', '.join(CONTROLLERS)}."
        ) from None


def controller_parameters(name: str) -> tuple[str, ...]:
    """The gains (keyword arguments) controller ``name`` takes, e.g. in a scenario table.

    Raises:
        ConfigurationError: Unknown name.
    """
    return controller_config(name).parameters


def make_controller(name: str, robot: RobotModel, dt: float, **gains: Any) -> Controller:
    """Build a controller from its name.

    Args:
        name: One of :data:`CONTROLLERS`, e.g. ``nnsmc`` or ``slotine_li``.
        robot: Nominal model.
        dt: Control period [s].
        **gains: Keyword arguments of the configuration's builder (Table 2 defaults otherwise).

    Raises:
        ConfigurationError: Unknown name, or a bad gain.
    """
    config = controller_config(name)
    try:
        return config(robot, dt, **gains)
    except TypeError as e:
        raise ConfigurationError(f"Bad parameters for controller {name!r}: {e}.") from e
