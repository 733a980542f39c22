"""An excitation as a scenario: the closed-loop check, and the scenario ``nnsmc-pin excite`` writes.

The excitation scenario is the base scenario with its ``[reference]`` replaced by the excitation's
table (``kind = "table"``, an npz of ``t, q_d, v_d, a_d`` beside the file), its duration set to
the excitation's, no payload (a payload that changes during the run would mix two models into one
fit) and no metric windows; everything else (robot, plant, friction, encoders, bench, controllers'
gains, ``[nominal]``) is the base scenario's, its relative paths made absolute.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError
from nnsmc_pin.identification.excitation import FourierExcitation
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.scenario.files import read_toml, scenario_path
from nnsmc_pin.scenario.gain_tables import constructor_options
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.resolved_run import build_plant, resolve_run
from nnsmc_pin.simulation.simulator import execute

TRACKING_BOUND = 0.1
"""The closed-loop check's largest tracking error [rad]: beyond it the run is not usable data."""

CHECK_CONTROLLER = "smc"
"""The law the check runs (a fixed-gain law that does not re-learn the model)."""


def closed_loop_check(
    scenario: Scenario,
    excitation: FourierExcitation,
    duration: float | None = None,
    controller: str = CHECK_CONTROLLER,
    bound: float = TRACKING_BOUND,
    engine: str = "auto",
) -> tuple[bool, str]:
    """Run ``controller`` of ``scenario`` on the excitation: ok if bounded, unsaturated, in ``bound``.

    Args:
        scenario: The scenario whose loop (plant, sampling, encoders, gains) runs the excitation.
        excitation: The candidate.
        duration: Simulated time [s]; one period by default.
        controller: The registered law to run.
        bound: Largest tracking error allowed [rad].
        engine: The simulation engine.

    Returns:
        ``(ok, note)``, the note one line with the largest error or where it diverged.
    """
    run_time = excitation.period if duration is None else duration
    checked = replace(
        scenario,
        reference=excitation.reference(run_time),
        duration=run_time,
        payload=replace(scenario.payload, times=np.zeros(1), masses=np.zeros(1)),
        windows=None,
    )
    robot = load_robot(checked.robot)
    law = make_controller(
        controller,
        checked.nominal_robot(robot),
        checked.dt,
        **constructor_options(checked.controllers.get(controller, {})),
    )
    try:
        spec = resolve_run(checked, law, plant=build_plant(checked, robot), duration=run_time)
        result = execute(spec, engine)
    except SimulationDivergedError as e:
        return False, f"{controller} diverged on the excitation: {' '.join(str(e).split())}"
    worst = float(np.abs(result.error).max())
    saturated = float(result.saturation.max())
    note = (
        f"{controller} on {run_time:g} s of the excitation: max |e| = {worst:.3g} rad (bound "
        f"{bound:g}), saturated {100 * saturated:.2g} % of the samples"
    )
    return worst <= bound and saturated == 0.0, note


def sampled_gain(scenario: Scenario, controller: str = CHECK_CONTROLLER) -> NDArray[np.float64] | None:
    """``K_j dt`` [kg m^2] of the scenario's ``controller`` (its ``robust_gain``); None unsampled."""
    if scenario.mode != "sampled":
        return None
    robot = load_robot(scenario.robot)
    law = make_controller(
        controller,
        scenario.nominal_robot(robot),
        scenario.dt,
        **constructor_options(scenario.controllers.get(controller, {})),
    )
    gain = getattr(getattr(law, "kernel_spec", lambda: None)(), "robust_gain", None)
    return None if gain is None else np.asarray(gain, dtype=float) * scenario.dt


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        number = float(value)
        if np.isnan(number):
            return "nan"
        if np.isinf(number):
            return "inf" if number > 0 else "-inf"
        return repr(number)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise ConfigurationError(f"Cannot write {value!r} ({type(value).__name__}) to a scenario file.")


def toml_text(data: dict[str, Any], prefix: str = "") -> str:
    """TOML text of nested tables of scalars and arrays (a scenario's parsed data)."""
    scalars = [(k, v) for k, v in data.items() if not isinstance(v, dict)]
    tables = [(k, v) for k, v in data.items() if isinstance(v, dict)]
    lines = [f"{_key(k)} = {_toml_value(v)}" for k, v in scalars]
    text = "\n".join(lines) + ("\n" if lines else "")
    for key, table in tables:
        name = f"{prefix}.{_key(key)}" if prefix else _key(key)
        body = toml_text(table, name)
        text += f"\n[{name}]\n{body}"
    return text


def _key(key: str) -> str:
    return key if key.replace("_", "").replace("-", "").isalnum() else _toml_value(key)


def excitation_scenario_data(
    base: str | os.PathLike[str], table: Path, duration: float, name: str
) -> dict[str, Any]:
    """The parsed data of the excitation scenario of ``base`` (see the module docstring)."""
    data, _ = read_toml(scenario_path(base))
    folder = scenario_path(base).resolve().parent
    if isinstance(data.get("robot"), str) and data["robot"].lower().endswith(".urdf"):
        data["robot"] = str((folder / data["robot"]).resolve())
    hydraulics = data.get("hydraulics", {})
    if isinstance(hydraulics.get("parameters"), str) and hydraulics["parameters"] != "bench":
        hydraulics["parameters"] = str((folder / hydraulics["parameters"]).resolve())
    nominal = data.get("nominal", {})
    if isinstance(nominal.get("model"), str):
        nominal["model"] = str((folder / nominal["model"]).resolve())
    data.pop("payload", None)
    data.pop("metrics", None)
    data["description"] = f"Excitation of {data.get('name') or Path(str(base)).stem} for identification"
    data["name"] = name
    data["duration"] = float(duration)
    data["reference"] = {"kind": "table", "file": table.name}
    return data


def write_excitation_scenario(
    base: str | os.PathLike[str],
    excitation: FourierExcitation,
    out: str | os.PathLike[str],
    periods: int = 1,
    step: float = 0.005,
) -> tuple[Path, Path]:
    """Write the excitation scenario ``out`` (.toml) and its table ``out``'s stem + ``.npz``.

    Returns:
        ``(scenario file, table file)``; the scenario loads (it is checked before returning).

    Raises:
        ConfigurationError: ``out`` does not end in ``.toml``, or ``periods < 1``.
    """
    file = Path(out)
    if file.suffix.lower() != ".toml":
        raise ConfigurationError(f"--out must name a .toml scenario file, got {str(out)!r}.")
    if periods < 1:
        raise ConfigurationError(f"periods must be >= 1, got {periods}.")
    duration = periods * excitation.period
    times = np.arange(int(round(duration / step)) + 1) * step
    q, v, a = excitation.table(times)
    table = file.with_suffix(".npz")
    np.savez(table, t=times, q_d=q, v_d=v, a_d=a)
    data = excitation_scenario_data(base, table, duration, file.stem)
    file.write_text(
        "# Written by `nnsmc-pin excite`: a Fourier excitation (its table beside this file).\n"
        + toml_text(data),
        encoding="utf-8",
    )
    load_scenario(file)
    return file, table
