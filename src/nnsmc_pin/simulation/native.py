"""The native engine: a :class:`SimulationSpec` executed by the compiled kernel ``nnsmc_pin._core``.

The kernel (C++17 on the Pinocchio of the ``pin`` wheel, bound with nanobind; sources in
``src/cpp/nnsmc/``, a header per concept named as its Python twin) runs a whole closed loop with
the GIL released: reference, plant (``aba`` of the true model per payload level, friction),
controller, integrator, measurement model, divergence detection and logging into preallocated
arrays. It is an implementation of the Python loop (:func:`~.simulator.run_python`), which stays
the specification: ``tests/test_native.py`` holds the two equal to 1e-9 for every built-in
controller and both modes.

What the kernel runs: the built-in controllers exactly (``pd``, ``pdg``, ``smc``, ``asmc``,
``slotine_li``, and the NNSMC composed with either built-in sensitivity and either built-in
adaptation law, which covers the configurations ``nnsmc``, ``nnsmc_fd`` and ``nnsmc_auto``; a user's
subclass is Python code, so it runs on the Python engine), sinusoidal and spline references
(waypoints and tables), the ``dp45``, ``rk4`` and ``ros2`` integrators, the encoder model, and the
hydraulic bench (:class:`~nnsmc_pin.simulation.hydraulics.plant.HydraulicPlant` with its built-in
valve, inner loop and actuators; ``src/cpp/nnsmc/hydraulics/``).
:func:`unsupported` says why a run is not among them.

Models cross into C++ as the text of ``pin.Model.saveToString()``, parsed once per
:class:`~nnsmc_pin.model.robot.RobotModel` and cached beside it; a batch shares them read-only
between threads, each run with its own ``pinocchio::Data``.
"""

from __future__ import annotations

import os
import warnings
import weakref
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from packaging.version import Version

from nnsmc_pin.controllers.adaptation import GradientAdaptation
from nnsmc_pin.controllers.adaptive_smc import AdaptiveSlidingModeController
from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.learning_rate import NormalizedGradientAdaptation
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.controllers.pd import PDController, PDGravityController
from nnsmc_pin.controllers.sensitivity import FiniteDifferenceSensitivity, ModelSensitivity
from nnsmc_pin.controllers.slotine_li import PARAMETERS_PER_BODY, SlotineLiController
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.exceptions import ConfigurationError, ModelLoadError, SimulationDivergedError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.simulation.actuators import ActuatorLimits
from nnsmc_pin.simulation.hydraulics.cylinder_actuator import CylinderActuator
from nnsmc_pin.simulation.hydraulics.inner_loop import InnerLoop
from nnsmc_pin.simulation.hydraulics.parameters import INNER_LOOP_MODES
from nnsmc_pin.simulation.hydraulics.plant import SIGNALS, ActuatorArrays, HydraulicPlant
from nnsmc_pin.simulation.hydraulics.rotary_actuator import RotaryActuator
from nnsmc_pin.simulation.hydraulics.servo_valve import ServoValve
from nnsmc_pin.simulation.integrators import DormandPrince45, FixedStepRK4, IntegrationStats
from nnsmc_pin.simulation.measurement import MeasurementModel
from nnsmc_pin.simulation.plant import JointFriction, PayloadSchedule, Plant
from nnsmc_pin.simulation.resolved_run import RunLog, SimulationSpec, assemble_result
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.rosenbrock import Rosenbrock2
from nnsmc_pin.trajectory import SinusoidalReference, SplineReference

_IMPORT_ERROR: str | None = None
try:
    from nnsmc_pin import _core  # type: ignore[attr-defined]
except ImportError as e:  # pragma: no cover - a broken build
    _core = None
    _IMPORT_ERROR = f"the compiled kernel nnsmc_pin._core does not import ({e})"
else:
    if Version(_core.pinocchio_version()) != Version(pin.__version__):  # pragma: no cover
        _IMPORT_ERROR = (
            f"the kernel was built against Pinocchio {_core.pinocchio_version()} but pin "
            f"{pin.__version__} is installed; reinstall nnsmc-pin (pip install --force-reinstall .)"
        )
        _core = None
_WARNED = False

BATCH = 32
"""Runs per kernel call in :func:`run_many`: bounds the memory of the logs in flight."""

Vector = NDArray[np.float64]

NATIVE_CONTROLLERS: tuple[type[Controller], ...] = (
    PDController,
    PDGravityController,
    SlidingModeController,
    NeuralSlidingModeController,
    AdaptiveSlidingModeController,
    SlotineLiController,
)
"""Controller classes the kernel implements, matched exactly (a subclass is Python code)."""

NATIVE_ADAPTATION_LAWS: dict[type, bool] = {
    GradientAdaptation: False,
    NormalizedGradientAdaptation: True,
}
"""The NNSMC adaptation laws the kernel implements, matched exactly, and whether each is the
normalized one (``AdaptationSpec.normalized``)."""

NATIVE_SENSITIVITIES: dict[type, bool] = {
    ModelSensitivity: False,
    FiniteDifferenceSensitivity: True,
}
"""The plant sensitivities the kernel implements, matched exactly, and whether each is the
finite-difference one (``SensitivitySpec.finite_difference``)."""

NATIVE_REFERENCES: tuple[type, ...] = (SinusoidalReference, SplineReference)
"""Reference classes the kernel samples, matched exactly (a subclass may override the sampling)."""

_DRIVES = (RotaryActuator, CylinderActuator)
"""The hydraulic actuators the kernel implements, matched exactly."""

_MODELS: weakref.WeakKeyDictionary[RobotModel, Any] = weakref.WeakKeyDictionary()


def available() -> bool:
    """Whether the compiled kernel imports and matches the installed Pinocchio."""
    return _IMPORT_ERROR is None


def warn_unavailable() -> None:
    """Warn once that ``engine="auto"`` falls back to Python because the kernel is missing."""
    global _WARNED
    if _IMPORT_ERROR is not None and not _WARNED:
        _WARNED = True
        warnings.warn(
            f"nnsmc-pin runs on the Python engine, about 25x slower: {_IMPORT_ERROR}. Reinstall "
            "with a C++ compiler present (pip install .).",
            RuntimeWarning,
            stacklevel=3,
        )


def unsupported(spec: SimulationSpec) -> str | None:
    """Why the kernel cannot run ``spec``, or None when it can."""
    if _IMPORT_ERROR is not None:
        return _IMPORT_ERROR
    plant = spec.plant
    if isinstance(plant, HydraulicPlant):
        reason = _hydraulic_unsupported(plant)
        if reason is not None:
            return reason
    parts: tuple[tuple[object, type], ...] = (
        (plant, HydraulicPlant if type(plant) is HydraulicPlant else Plant),
        (plant.friction, JointFriction),
        (plant.payload, PayloadSchedule),
        (plant.actuators, ActuatorLimits),
    )
    for value, builtin in parts:
        if type(value) is not builtin:
            return f"the plant's {type(value).__name__} is not the built-in {builtin.__name__}"
    controller = spec.controller
    kind = type(controller)
    if kind not in NATIVE_CONTROLLERS:
        parent = next((c for c in NATIVE_CONTROLLERS if isinstance(controller, c)), None)
        if parent is not None:
            return (
                f"controller {kind.__name__} is not a built-in controller: it subclasses "
                f"{parent.__name__}, and its Python code may change what the kernel computes "
                "(use engine='python', or compose the built-in class instead of subclassing it)"
            )
        return (
            f"controller {kind.__name__} is not a built-in controller (the kernel runs "
            f"{', '.join(sorted(c.__name__ for c in NATIVE_CONTROLLERS))})"
        )
    if isinstance(controller, NeuralSlidingModeController):
        # The NNSMC's behaviour is its composition; the kernel runs the built-in parts.
        law, sensitivity = controller.adaptation, controller.sensitivity
        if type(law) not in NATIVE_ADAPTATION_LAWS:
            return (
                f"adaptation law {type(law).__name__} is not built in (the kernel runs "
                f"{' and '.join(kind.__name__ for kind in NATIVE_ADAPTATION_LAWS)})"
            )
        if type(sensitivity) not in NATIVE_SENSITIVITIES:
            return (
                f"sensitivity {type(sensitivity).__name__} is not built in (the kernel runs "
                f"{' and '.join(kind.__name__ for kind in NATIVE_SENSITIVITIES)})"
            )
        if isinstance(sensitivity, ModelSensitivity) and sensitivity.robot is not controller.robot:
            return "the ModelSensitivity is built on another model than the controller's"
    if type(spec.reference) not in NATIVE_REFERENCES:
        return (
            f"reference {type(spec.reference).__name__} is not built in (the kernel runs "
            f"{' and '.join(r.__name__ for r in NATIVE_REFERENCES)})"
        )
    if spec.integrator is not None and type(spec.integrator) not in (
        DormandPrince45,
        FixedStepRK4,
        Rosenbrock2,
    ):
        return f"integrator {type(spec.integrator).__name__} is not built in"
    if spec.measurement is not None and type(spec.measurement) is not MeasurementModel:
        return f"measurement model {type(spec.measurement).__name__} is not built in"
    return None


def _hydraulic_unsupported(plant: HydraulicPlant) -> str | None:
    """Why the kernel cannot run this hydraulic plant, or None.

    The kernel takes one valve, one fluid, one set of actuator arrays and one cylinder geometry,
    as :class:`HydraulicPlant` builds them; parts replaced or rebuilt apart from the plant are
    Python code, or differ from what the kernel would be given.
    """
    if type(plant) is not HydraulicPlant:
        return f"the plant {type(plant).__name__} is not the built-in HydraulicPlant"
    loop = plant.inner_loop
    for part, builtin in ((plant.valve, ServoValve), (loop, InnerLoop)):
        if type(part) is not builtin:
            return f"the hydraulic plant's {type(part).__name__} is not the built-in {builtin.__name__}"
    drives = plant.drives
    if any(type(drive) not in _DRIVES for drive in drives):
        return "a hydraulic actuator is not a built-in RotaryActuator or CylinderActuator"
    fluid, arrays = plant.parameters.fluid, plant.arrays
    consistent = (
        loop.mode in INNER_LOOP_MODES
        and loop.valve == plant.valve
        and (loop.bulk_modulus, loop.supply_pressure, loop.tank_pressure)
        == (fluid.bulk_modulus, fluid.supply_pressure, fluid.tank_pressure)
        and all(
            np.array_equal(mine, theirs)
            for mine, theirs in (
                (loop.area_a, arrays.area_a),
                (loop.area_b, arrays.area_b),
                (loop.leakage, arrays.leakage),
            )
        )
        and len({drives[joint].cylinder for joint in arrays.cylinders}) <= 1  # type: ignore[union-attr]
    )
    if not consistent:
        return (
            "the hydraulic plant's inner loop, valve or cylinders were changed apart from the "
            "plant; build a HydraulicPlant from changed HydraulicParameters instead"
        )
    return None


def run(spec: SimulationSpec) -> SimulationResult:
    """Execute ``spec`` on the kernel; the controller keeps its final adapted state.

    Raises:
        ConfigurationError: The kernel does not support ``spec`` (see :func:`unsupported`).
        SimulationDivergedError: As :func:`~nnsmc_pin.simulation.simulator.simulate`.
    """
    result = run_many([spec], threads=1)[0]
    if isinstance(result, SimulationDivergedError):
        raise result
    return result


def run_many(
    specs: Sequence[SimulationSpec], threads: int | None = None
) -> list[SimulationResult | SimulationDivergedError]:
    """Execute many runs on a pool of threads; a diverged run gives its error, the others go on.

    Args:
        specs: The runs; each controller object must appear in one run only.
        threads: Worker threads; all cores by default.

    Raises:
        ConfigurationError: The kernel does not support one of the runs, or a controller is
            shared between runs.
    """
    for spec in specs:
        reason = unsupported(spec)
        if reason is not None:
            raise ConfigurationError(f"The native engine cannot run this simulation: {reason}.")
    require_own_controllers(specs)
    count = (os.cpu_count() or 1) if threads is None else threads
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ConfigurationError(f"threads must be an integer >= 1, got {threads!r}.")
    results: list[SimulationResult | SimulationDivergedError] = []
    for first in range(0, len(specs), BATCH):
        chunk = specs[first : first + BATCH]
        natives = [_run_spec(spec) for spec in chunk]
        try:
            outputs = _core.simulate_batch(natives, count)
        except (ValueError, RuntimeError, MemoryError) as e:  # the kernel's checks, or no memory
            raise ConfigurationError(
                f"The native engine refused the run specification: {e}. Run it with "
                "engine='python' to see which value is wrong, and report the case."
            ) from e
        del natives
        while outputs:  # the C++ logs are freed as their copies are made
            results.append(_finish(chunk[len(results) - first], outputs.pop(0)))
    return results


def require_own_controllers(specs: Sequence[SimulationSpec]) -> None:
    """Raise :class:`ConfigurationError` if two runs share a controller (it holds their state)."""
    if len({id(spec.controller) for spec in specs}) != len(specs):
        raise ConfigurationError(
            "Each run of a batch needs its own controller object (they hold the adapted state): "
            "build one per run, e.g. with make_controller."
        )


def native_model(robot: RobotModel) -> Any:
    """The kernel's read-only copy of ``robot.model``, parsed once per :class:`RobotModel`."""
    model = _MODELS.get(robot)
    if model is None:
        try:
            model = _MODELS[robot] = _core.Model(robot.model.saveToString())
        except (ValueError, RuntimeError) as e:
            raise ModelLoadError(
                f"The native engine could not read the model of {robot.name!r} ({e}); use "
                "engine='python' for it."
            ) from e
    return model


def floor(plant: RobotModel, nominal: RobotModel, evaluations: int) -> None:
    """Two ``rnea`` and one ``aba`` per evaluation, nothing else: the kernel's lower bound.

    Args:
        plant: Model of the forward dynamics.
        nominal: Model of the two inverse-dynamics calls.
        evaluations: Right-hand-side evaluations to reproduce, >= 0.

    Raises:
        ConfigurationError: ``evaluations`` is not an integer >= 0, or the models differ in size.
    """
    if isinstance(evaluations, bool) or not isinstance(evaluations, int) or evaluations < 0:
        raise ConfigurationError(f"evaluations must be an integer >= 0, got {evaluations!r}.")
    if plant.nv != nominal.nv:
        raise ConfigurationError(
            f"The floor needs two models of one size, got {plant.nv} and {nominal.nv} joints."
        )
    rng = np.random.default_rng(0)
    q, v, tau = (rng.uniform(-1.0, 1.0, plant.nv) for _ in range(3))
    _core.pinocchio_floor(native_model(plant), native_model(nominal), q, v, tau, int(evaluations))


def _run_spec(spec: SimulationSpec) -> Any:
    timing, plant = spec.timing, spec.plant
    native = _core.RunSpec()
    native.plant.robot = native_model(plant.robot)
    attachment = plant.attachment
    native.plant.payload_joint = attachment.joint
    native.plant.lever, native.plant.inertia_per_kg = attachment.lever, attachment.inertia_per_kg
    first_steps, masses = plant.payload.changes(timing.dt, timing.steps)
    native.plant.change_steps, native.plant.change_masses = first_steps.tolist(), masses.tolist()
    native.plant.viscous = plant.friction.viscous
    native.plant.coulomb = plant.friction.coulomb
    actuators = native.plant.actuators
    actuators.torque, actuators.limited = plant.actuators.torque, plant.actuators.limited
    if plant.actuators.rate is not None:
        actuators.rate = plant.actuators.rate
    native.reference = native_reference(spec.reference)
    native.q0, native.v0 = spec.q0, spec.v0
    native.sampled = timing.mode == "sampled"
    native.dt, native.steps, native.every = timing.dt, timing.steps, timing.every
    if native.sampled:  # the plant's start and step, as run_python computes them
        plant.load_payload(float(masses[0]))
        plant.start(spec.q0, spec.v0)
        native.substeps = plant.substeps_for(timing.dt, timing.substeps)
    if isinstance(plant, HydraulicPlant):
        _hydraulics(native.hydraulics, plant)
    _integrator(native.integrator, spec.integrator)
    if spec.measurement is not None:
        _measurement(native.measurement, spec.measurement, timing.dt, timing.steps, plant.nv)
    native.position_limit = spec.limits.position
    native.velocity_limit = spec.limits.velocity
    native.torque_limit = spec.limits.torque
    native.adapt = spec.adapt
    _controller(native.controller, spec.controller)
    return native


def native_reference(reference: object) -> Any:
    """The kernel's ``ReferenceSpec`` of a built-in reference, with the Python side's floats.

    Raises:
        ConfigurationError: ``reference`` is not one of :data:`NATIVE_REFERENCES`.
    """
    native = _core.ReferenceSpec()
    if type(reference) is SinusoidalReference:
        native.kind = _core.SINUSOID
        sinusoid = native.sinusoid
        sinusoid.offset, sinusoid.amplitude = reference.offset, reference.amplitude
        sinusoid.omega, sinusoid.phase = reference.omega, reference.phase
        sinusoid.speed, sinusoid.curvature = reference.speed, reference.curvature
    elif type(reference) is SplineReference:
        native.kind = _core.PIECEWISE_POLYNOMIAL
        polynomial = native.piecewise_polynomial
        dof = reference.dof
        polynomial.breaks = reference.breaks
        polynomial.degree = reference.degree
        # (k, count, n) -> (k count, n): row i count + j is power (degree - j) of piece i
        polynomial.coefficients = reference.coefficients.reshape(-1, dof)
        polynomial.velocity = reference.velocity_coefficients.reshape(-1, dof)
        polynomial.acceleration = reference.acceleration_coefficients.reshape(-1, dof)
    else:
        raise ConfigurationError(
            f"The native engine cannot sample a {type(reference).__name__}: it runs "
            f"{' and '.join(r.__name__ for r in NATIVE_REFERENCES)}."
        )
    return native


def _hydraulics(native: Any, plant: HydraulicPlant) -> None:
    """The kernel's ``HydraulicSpec`` of a started plant: what its right-hand side reads."""
    native.enabled = True
    fluid = plant.parameters.fluid
    native.fluid.supply_pressure, native.fluid.tank_pressure = fluid.supply_pressure, fluid.tank_pressure
    native.fluid.bulk_modulus = fluid.bulk_modulus
    valve, parameters = native.valve, plant.valve.parameters
    valve.omega, valve.damping, valve.overlap = parameters.omega, parameters.damping, parameters.overlap
    valve.transition_pressure = parameters.transition_pressure
    valve.flow_coefficient = parameters.flow_coefficient
    native.inner_loop.direct = plant.inner_loop.mode == "direct"
    native.inner_loop.force_bandwidth = plant.inner_loop.force_bandwidth
    arrays = plant.arrays
    for name in ActuatorArrays._fields:
        setattr(native, name, list(arrays.cylinders) if name == "cylinders" else getattr(arrays, name))
    for joint in arrays.cylinders[:1]:  # one geometry for all, see unsupported
        cylinder = plant.drives[joint].cylinder  # type: ignore[union-attr]
        spec = native.cylinder
        spec.d0, spec.d1, spec.d2, spec.q3_max = cylinder.d0, cylinder.d1, cylinder.d2, cylinder.q3_max
    native.initial_state = plant.state


def _integrator(native: Any, integrator: object) -> None:
    if isinstance(integrator, FixedStepRK4):
        native.method, native.step = _core.RK4, integrator.step
    elif isinstance(integrator, (DormandPrince45, Rosenbrock2)):
        native.method = _core.DP45 if isinstance(integrator, DormandPrince45) else _core.ROS2
        if isinstance(integrator, Rosenbrock2):
            native.jacobian_every = integrator.jacobian_every
        native.rtol, (native.atol_q, native.atol_v) = integrator.rtol, integrator.atol
        native.first_step = integrator.first_step or 0.0
        native.min_step, native.max_step = integrator.min_step, integrator.max_step
        native.safety, native.min_factor = integrator.safety, integrator.min_factor
        native.max_factor, native.max_rejections = integrator.max_factor, integrator.max_rejections


def _measurement(native: Any, model: MeasurementModel, dt: float, steps: int, nv: int) -> None:
    native.enabled = True
    native.resolution = model.resolution
    native.beta = model.filter_factor(dt)
    position, velocity = model.noise_tables(steps, nv)
    if position is not None:
        native.position_noise = position
    if velocity is not None:
        native.velocity_noise = velocity


def _controller(native: Any, controller: Controller) -> None:
    native.nominal = native_model(controller.robot)
    if isinstance(controller, PDController):
        native.kind = _core.PD
        native.pd.kp, native.pd.kd = controller.kp, controller.kd
        native.pd.gravity = isinstance(controller, PDGravityController)
    elif isinstance(controller, SlidingModeController):
        native.kind = _core.SMC
        native.smc.slope = controller.slope
        native.smc.robust_gain = controller.robust_gain
        native.smc.switching_gain = controller.switching_gain
    elif isinstance(controller, NeuralSlidingModeController):
        native.kind = _core.NNSMC
        _nnsmc(native.nnsmc, controller)
    elif isinstance(controller, AdaptiveSlidingModeController):
        native.kind = _core.ASMC
        spec = native.asmc
        for name in (
            "slope",
            "robust_gain",
            "switching_gain",
            "adaptation_rate",
            "dead_zone",
            "boundary_layer",
            "min_switching_gain",
            "max_switching_gain",
            "decrease",
            "dt",
        ):
            setattr(spec, name, getattr(controller, name))
    elif isinstance(controller, SlotineLiController):
        native.kind = _core.SLOTINE_LI
        spec = native.slotine_li
        spec.slope, spec.damping = controller.slope, controller.damping
        spec.adaptation_gain, spec.parameters = controller.adaptation_gain, controller.parameters
        spec.min_mass, spec.min_eigenvalue = controller.min_mass, controller.min_eigenvalue
        spec.dt, spec.log_masses = controller.dt, controller.bodies == controller.robot.nv


def _nnsmc(native: Any, controller: NeuralSlidingModeController) -> None:
    native.weights = controller.weights.values
    native.offset_input = controller.offset_input  # Eq. (21), the network's
    law, adaptation = controller.adaptation, native.adaptation
    adaptation.lower, adaptation.upper = law.box.lower, law.box.upper
    adaptation.full_gradient = law.full_gradient
    adaptation.normalized = NATIVE_ADAPTATION_LAWS[type(law)]
    if isinstance(law, NormalizedGradientAdaptation):
        adaptation.gain_dead_zone, adaptation.slope_dead_zone = law.gain_dead_zone, law.slope_dead_zone
        adaptation.max_step, adaptation.epsilon = law.max_step, law.epsilon
        adaptation.beta = law.beta
        adaptation.mean_square = law.mean_square
    else:
        assert isinstance(law, GradientAdaptation)
        adaptation.learning_rates = law.learning_rates
        adaptation.gain_threshold = law.gain_threshold
        adaptation.slope_threshold = law.slope_threshold
    sensitivity, estimator = controller.sensitivity, native.sensitivity
    estimator.finite_difference = NATIVE_SENSITIVITIES[type(sensitivity)]
    if isinstance(sensitivity, FiniteDifferenceSensitivity):
        estimator.regularization = sensitivity.regularization
        estimator.regularization_squared = sensitivity.regularization**2
        estimator.bound, estimator.smoothing = sensitivity.bound, sensitivity.smoothing
        estimator.sign_only = sensitivity.sign_only
        estimator.estimate = sensitivity.estimate
        q_previous, tau_previous, tau_before = sensitivity.history
        estimator.observed = 0 if q_previous is None else 1 if tau_before is None else 2
        if q_previous is not None:
            estimator.q_previous = q_previous
        if tau_previous is not None:
            estimator.tau_previous = tau_previous
        if tau_before is not None:
            estimator.tau_before = tau_before
    else:
        assert isinstance(sensitivity, ModelSensitivity)
        estimator.scale = sensitivity.scale


def _gains(names: list[str], table: Vector) -> dict[str, Vector]:
    """The logged gains by the names of ``controller.adapted_gains()``.

    The kernel's ``log_gains`` writes them in that order, as equal-width blocks of columns.
    """
    if not names:
        return {}
    width = table.shape[1] // len(names)
    return {name: table[:, i * width : (i + 1) * width].copy() for i, name in enumerate(names)}


def _restore(controller: Controller, state: Vector) -> None:
    """Give the controller object its final adapted state, as after a Python run."""
    nv = controller.robot.nv
    if isinstance(controller, NeuralSlidingModeController):
        controller.weights.values[...] = state[: 5 * nv].reshape(5, nv)
        law = controller.adaptation
        if isinstance(law, NormalizedGradientAdaptation):
            law.mean_square[...] = state[5 * nv : 10 * nv].reshape(5, nv)
        sensitivity = controller.sensitivity
        if isinstance(sensitivity, FiniteDifferenceSensitivity):
            block = state[10 * nv :]
            observed = int(block[4 * nv])
            sensitivity.restore(
                block[:nv],
                (
                    block[nv : 2 * nv] if observed >= 1 else None,
                    block[2 * nv : 3 * nv] if observed >= 1 else None,
                    block[3 * nv : 4 * nv] if observed >= 2 else None,
                ),
            )
    elif isinstance(controller, AdaptiveSlidingModeController):
        controller.switching_gain = state.copy()
    elif isinstance(controller, SlotineLiController):
        controller.parameters = state.copy()
        assert controller.parameters.size == PARAMETERS_PER_BODY * controller.bodies


def _finish(spec: SimulationSpec, output: Any) -> SimulationResult | SimulationDivergedError:
    initial = {name: np.array(value) for name, value in spec.controller.adapted_gains().items()}
    rows = int(output.rows)
    log = RunLog(
        np.array(output.q),
        np.array(output.v),
        np.array(output.tau),
        np.array(output.tau_cmd),
        np.array(output.q_read) if spec.measurement is not None else None,
        np.array(output.v_read) if spec.measurement is not None else None,
        _gains(list(initial), np.asarray(output.gains)),
        initial_gains=initial,
    )
    _restore(spec.controller, np.asarray(output.final_state))
    plant = spec.plant
    plant.load_payload(float(output.payload_mass))  # the plant as a Python run leaves it
    if isinstance(plant, HydraulicPlant):
        hydraulics = output.hydraulics
        log.signals = {name: np.array(getattr(hydraulics, name)) for name in SIGNALS}
        plant.state, plant.tau_ref = np.array(output.plant_state), np.array(output.plant_command)
    integrator = spec.integrator
    if integrator is not None:
        stats = output.stats
        integrator.stats = IntegrationStats(
            stats.accepted, stats.rejected, stats.evaluations, stats.smallest_step, stats.largest_step
        )
    period = spec.timing.every * spec.timing.dt
    if output.status == _core.LEFT_LIMITS:
        error = log.divergence(rows - 1, rows, spec.limits, spec.plant, period)
        assert error is not None
        return error
    if output.status == _core.STEP_FAILED:
        f = output.failure
        where = (f.t, f.tried, f.h, f.norm, f.rejections, np.array(f.y), np.array(f.ratio))
        if isinstance(integrator, Rosenbrock2):
            return integrator.divergence_error(*where)
        assert isinstance(integrator, DormandPrince45)
        return integrator.divergence_error(*where, np.array(f.stages))
    return assemble_result(spec, log)
