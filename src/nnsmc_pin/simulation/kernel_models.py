"""The kernel's copies of the robot models, and the rigid-body terms a run evaluates by.

A model crosses into C++ as the text of ``pin.Model.saveToString()``, parsed once per
:class:`~nnsmc_pin.model.robot.RobotModel` and choice of dynamics and cached beside it; a batch
shares them read-only between threads. A run's terms are Pinocchio's generic algorithms or their
generated code (:mod:`~nnsmc_pin.simulation.generated_dynamics`), as :func:`run_dynamics` decides.
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np

from nnsmc_pin.exceptions import (
    ConfigurationError,
    GeneratedDynamicsError,
    KernelUnsupported,
    ModelLoadError,
)
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.simulation import generated_dynamics
from nnsmc_pin.simulation.compiled_kernel import _core
from nnsmc_pin.simulation.hints import PYTHON_ENGINE
from nnsmc_pin.simulation.resolved_run import SimulationSpec
from nnsmc_pin.user_warnings import warn_user
from nnsmc_pin.validation import check_scalar

_MODELS: weakref.WeakKeyDictionary[RobotModel, dict[str, Any]] = weakref.WeakKeyDictionary()
_WARNED_DYNAMICS = False


def run_dynamics(spec: SimulationSpec) -> str:
    """``"generated"`` or ``"pinocchio"``: the rigid-body terms the kernel evaluates for ``spec``.

    Its ``dynamics``, or by default generated where the plant's and the controller's models build,
    else Pinocchio's algorithms with one warning.

    Raises:
        GeneratedDynamicsError: ``dynamics="generated"`` and a model's library does not build.
    """
    if spec.dynamics == "pinocchio":
        return "pinocchio"
    try:
        for robot in (spec.plant.robot, spec.controller.robot):
            native_model(robot, "generated")
    except GeneratedDynamicsError as e:
        if spec.dynamics == "generated":
            raise
        global _WARNED_DYNAMICS
        if not _WARNED_DYNAMICS:
            _WARNED_DYNAMICS = True
            warn_user(f"{e} The native engine calls Pinocchio's algorithms instead.")
        return "pinocchio"
    return "generated"


def native_model(robot: RobotModel, dynamics: str = "pinocchio") -> Any:
    """The kernel's read-only copy of ``robot.model``, parsed once per :class:`RobotModel`.

    With ``dynamics="generated"`` it evaluates by the model's generated library.

    Raises:
        ModelLoadError: The kernel cannot read the model.
        GeneratedDynamicsError: ``dynamics="generated"`` and the library does not build or load.
    """
    models = _MODELS.setdefault(robot, {})
    model = models.get(dynamics)
    if model is None:
        try:
            model = _core.Model(robot.model.saveToString())
        except (ValueError, RuntimeError) as e:
            raise ModelLoadError(
                f"The native engine could not read the model of {robot.name!r} ({e}); use "
                f"{PYTHON_ENGINE} for it."
            ) from e
        if dynamics == "generated":
            generated_dynamics.load(model, robot.model)
        models[dynamics] = model
    return model


def floor(plant: RobotModel, nominal: RobotModel, evaluations: int, dynamics: str = "pinocchio") -> None:
    """Two ``rnea`` and one ``aba`` per evaluation, nothing else: the kernel's lower bound.

    Args:
        plant: Model of the forward dynamics.
        nominal: Model of the two inverse-dynamics calls.
        evaluations: Right-hand-side evaluations to reproduce, >= 0.
        dynamics: ``"pinocchio"`` (its generic algorithms) or ``"generated"`` (their generated
            code), as a run evaluates them.

    Raises:
        ConfigurationError: ``evaluations`` is not an integer >= 0, or the models differ in size.
        GeneratedDynamicsError: ``dynamics="generated"`` and a library does not build.
    """
    check_scalar(evaluations, "evaluations", integer=True, minimum=0)
    if plant.nv != nominal.nv:
        raise ConfigurationError(
            f"The floor needs two models of one size, got {plant.nv} and {nominal.nv} joints."
        )
    rng = np.random.default_rng(0)
    q, v, tau = (rng.uniform(-1.0, 1.0, plant.nv) for _ in range(3))
    _core.pinocchio_floor(
        native_model(plant, dynamics), native_model(nominal, dynamics), q, v, tau, int(evaluations)
    )


class ModelParser:
    """The kernel's form of a record's non-record values: a model parsed once per dynamics."""

    def __init__(self, dynamics: str):
        self.dynamics = dynamics

    def __call__(self, value: object) -> Any:
        """The kernel's model of a :class:`RobotModel`; any other value is refused."""
        if isinstance(value, RobotModel):
            return native_model(value, self.dynamics)
        raise KernelUnsupported(f"the kernel cannot take a {type(value).__name__}")
