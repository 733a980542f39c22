"""Scenarios as data: TOML files that describe a robot, a reference, a payload and friction.

The bundled scenarios live in ``nnsmc_pin/scenarios``; :func:`load_scenario` takes their name or the
path of a file of your own. Angles are in degrees in the files (keys ending in ``_deg``) and in radians
everywhere after loading.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError, NnsmcError
from nnsmc_pin.resources import scenario_dir
from nnsmc_pin.simulation.integrators import integrator_from_table
from nnsmc_pin.simulation.plant import PayloadSchedule
from nnsmc_pin.trajectory import SinusoidalReference

SIMULATION_MODES = ("sampled", "continuous")
"""How the controller meets the integrator, see :func:`nnsmc_pin.simulation.simulator.simulate`."""


@dataclass(frozen=True)
class Scenario:
    """A closed-loop experiment.

    Attributes:
        name: Scenario name.
        description: One line of text.
        robot: Robot name or URDF path, as :func:`nnsmc_pin.load_robot` takes it.
        duration: Simulated time [s].
        dt: Control period [s]: the controller's sampling and adaptation period in both modes.
        reference: Joint reference.
        payload: End-effector payload over time.
        viscous_friction: f1 [N m s/rad]. Shape (n,).
        coulomb_friction: f2 [N m]. Shape (n,).
        controllers: Per-controller gain overrides, raw from the file (``[controllers.NAME]``).
        source: File the scenario was read from.
        mode: ``"sampled"`` (control law at ``dt``, zero-order hold) or ``"continuous"`` (control
            law evaluated at every stage of the integrator, adaptation once per ``dt``). Key
            ``mode``.
        substeps: RK4 steps per control period in sampled mode, >= 1. Key ``substeps``.
        integrator: Continuous-mode integrator options, raw from the optional ``[integrator]``
            table (``method = "dp45"`` with ``rtol``, ``atol``, ... or ``method = "rk4"`` with
            ``step``, see :func:`nnsmc_pin.simulation.integrators.integrator_from_table`); None
            means Dormand-Prince 5(4) with its default tolerances.
        log_period: Spacing of the recorded samples [s], a multiple of ``dt``; ``dt`` when None.
            Key ``log_period``.
        measurement: Encoder model options, raw from the optional ``[measurement]`` table (keys of
            :class:`nnsmc_pin.simulation.measurement.MeasurementModel`); None when absent, which
            means the controller reads the true state.
    """

    name: str
    description: str
    robot: str
    duration: float
    dt: float
    reference: SinusoidalReference
    payload: PayloadSchedule
    viscous_friction: NDArray[np.float64]
    coulomb_friction: NDArray[np.float64]
    controllers: dict[str, dict[str, Any]]
    source: Path
    mode: str = "sampled"
    substeps: int = 1
    log_period: float | None = None
    measurement: dict[str, Any] | None = None
    integrator: dict[str, Any] | None = None


def bundled_scenarios() -> list[str]:
    """Names of the scenarios that ship with the package."""
    return sorted(path.stem for path in scenario_dir().glob("*.toml") if "sweep" not in path.stem)


def load_scenario(name_or_path: str | os.PathLike[str]) -> Scenario:
    """Load a bundled scenario by name (e.g. ``"paper-sim"``) or a scenario TOML file.

    Raises:
        ConfigurationError: Unknown name, unreadable file, or an invalid or missing entry.
    """
    path = Path(name_or_path)
    if not path.is_file():
        path = scenario_dir() / f"{name_or_path}.toml"
    if not path.is_file():
        raise ConfigurationError(
            f"No scenario {str(name_or_path)!r}: not a file, and not one of the bundled scenarios "
            f"{bundled_scenarios()}."
        )
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ConfigurationError(f"Scenario file {str(path)!r} is not valid TOML: {e}.") from e
    if "grid" in data and "reference" not in data:
        raise ConfigurationError(
            f"{str(path)!r} is a sweep spec, not a scenario: run it with `nnsmc-pin sweep {path}`."
        )
    try:
        return _parse(data, path)
    except NnsmcError as e:
        raise ConfigurationError(f"Scenario file {str(path)!r}: {e}") from e


def _require(table: dict[str, Any], key: str, where: str) -> Any:
    if key not in table:
        raise ConfigurationError(f"missing key {key!r} in [{where}].")
    return table[key]


def _vector(table: dict[str, Any], key: str, where: str, n: int) -> NDArray[np.float64]:
    value = _require(table, key, where)
    try:
        array = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except (TypeError, ValueError) as e:
        raise ConfigurationError(
            f"[{where}].{key} must be a number or a list of {n} numbers, got {value!r}."
        ) from e
    if not np.all(np.isfinite(array)):
        raise ConfigurationError(f"[{where}].{key} must be finite, got {value!r}.")
    return array


def _positive(table: dict[str, Any], key: str) -> float:
    value = _require(table, key, "top level")
    if not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0.0:
        raise ConfigurationError(f"{key} must be a positive number, got {value!r}.")
    return float(value)


def _parse(data: dict[str, Any], path: Path) -> Scenario:
    ref = _require(data, "reference", "top level")
    n = len(_require(ref, "offset_deg", "reference"))
    reference = SinusoidalReference.from_degrees(
        _vector(ref, "offset_deg", "reference", n),
        _vector(ref, "amplitude_deg", "reference", n),
        _vector(ref, "period", "reference", n),
        _vector(ref, "phase_deg", "reference", n),
    )
    payload_table = data.get("payload", {"times": [0.0], "masses": [0.0]})
    payload = PayloadSchedule(
        np.asarray(_require(payload_table, "times", "payload"), dtype=float),
        np.asarray(_require(payload_table, "masses", "payload"), dtype=float),
    )
    friction = data.get("friction", {"viscous": 0.0, "coulomb": 0.0})
    viscous = _vector(friction, "viscous", "friction", n)
    coulomb = _vector(friction, "coulomb", "friction", n)
    if np.any(viscous < 0.0) or np.any(coulomb < 0.0):
        raise ConfigurationError(
            f"friction coefficients must be >= 0, got viscous={viscous}, coulomb={coulomb}."
        )
    duration, dt = _positive(data, "duration"), _positive(data, "dt")
    if dt > duration:
        raise ConfigurationError(f"dt={dt} s is longer than duration={duration} s.")
    controllers = data.get("controllers", {})
    if not isinstance(controllers, dict):
        raise ConfigurationError(f"[controllers] must be a table, got {controllers!r}.")
    mode = data.get("mode", "sampled")
    if mode not in SIMULATION_MODES:
        raise ConfigurationError(f"mode must be one of {list(SIMULATION_MODES)}, got {mode!r}.")
    substeps = data.get("substeps", 1)
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ConfigurationError(f"substeps must be an integer >= 1, got {substeps!r}.")
    log_period = _positive(data, "log_period") if "log_period" in data else None
    measurement = data.get("measurement")
    if measurement is not None and not isinstance(measurement, dict):
        raise ConfigurationError(f"[measurement] must be a table, got {measurement!r}.")
    integrator = data.get("integrator")
    if integrator is not None:
        if not isinstance(integrator, dict):
            raise ConfigurationError(f"[integrator] must be a table, got {integrator!r}.")
        integrator_from_table(integrator).check_period(dt)
    return Scenario(
        name=str(data.get("name", path.stem)),
        description=str(data.get("description", "")),
        robot=str(data.get("robot", "manipulator_3dof")),
        duration=duration,
        dt=dt,
        reference=reference,
        payload=payload,
        viscous_friction=viscous,
        coulomb_friction=coulomb,
        controllers=controllers,
        source=path,
        mode=mode,
        substeps=substeps,
        log_period=log_period,
        measurement=measurement,
        integrator=integrator,
    )
