"""Reading a sweep spec: a TOML file, or a bundled one by name, into a checked :class:`SweepSpec`."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.exceptions import ConfigurationError, NnsmcError, SchemaError
from nnsmc_pin.resources import scenario_dir
from nnsmc_pin.scenario.files import read_toml
from nnsmc_pin.scenario.gain_tables import check_gains
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.schema import Source, check_value, closest, number, validate
from nnsmc_pin.sweep.axes import RATE_SCALES
from nnsmc_pin.sweep.builder import base_axes
from nnsmc_pin.sweep.controller_entry import ControllerEntry
from nnsmc_pin.sweep.definition import SweepSpec
from nnsmc_pin.sweep.file_format import SWEEP_SCHEMA


def resolve_spec_path(name_or_path: str | os.PathLike[str]) -> Path:
    """A spec file: the path itself, or a bundled spec by name (e.g. ``"sweep-paper"``).

    Raises:
        ConfigurationError: Neither a file nor a bundled spec.
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    if path.is_dir():
        raise ConfigurationError(f"{str(path)!r} is a folder, not a sweep spec: pass a .toml file.")
    bundled = scenario_dir() / f"{name_or_path}.toml"
    if bundled.is_file():
        return bundled
    available = sorted(p.stem for p in scenario_dir().glob("*sweep*.toml"))
    raise ConfigurationError(
        f"No sweep spec {str(name_or_path)!r}: not a file, and not one of the bundled specs {available}."
    )


def load_sweep_spec(name_or_path: str | os.PathLike[str]) -> SweepSpec:
    """Read a sweep spec TOML file, or a bundled one by name.

    Raises:
        ConfigurationError: Unreadable file, unknown key, or an invalid value; the message names
            the offending key.
    """
    path = resolve_spec_path(name_or_path)
    data, source = read_toml(path, "sweep spec")
    return parse_sweep_spec(data, path, source)


def parse_sweep_spec(
    data: dict[str, Any], path: Path | None = None, source: Source | None = None
) -> SweepSpec:
    """Build a :class:`SweepSpec` from the parsed TOML (see :func:`load_sweep_spec`).

    Args:
        data: The TOML document as a dictionary.
        path: The file it came from; a relative ``scenario`` path is resolved against its folder.
        source: Its text, to locate errors by line.
    """
    source = source or Source(path)
    values = validate(data, SWEEP_SCHEMA, source)
    scenario_ref = values["scenario"]
    if path is not None and (path.parent / scenario_ref).is_file():
        scenario_ref = str(path.parent / scenario_ref)
    try:
        scenario = load_scenario(scenario_ref)
    except SchemaError:
        raise
    except NnsmcError as e:
        raise source.error((), "scenario", str(e)) from e
    duration = values["duration"] or scenario.duration

    names = values["controllers"]
    gains, variants = values["gains"], values["variants"]
    entries = []
    for label in names:
        if label in variants:
            variant = dict(variants[label])
            controller = variant.pop("controller", None)
            if not isinstance(controller, str):
                raise source.error(
                    ("variants", label),
                    "controller",
                    f"needs the registry name of the controller, one of {list(CONTROLLERS)}; got "
                    f"{controller!r}.",
                )
            merged = {
                **scenario.controllers.get(controller, {}),
                **_gain_table_of(controller, variant, source, ("variants", label)),
            }
        else:
            controller = label
            if controller not in CONTROLLERS:
                raise source.error(
                    (),
                    "controllers",
                    f"unknown controller {label!r}{closest(label, CONTROLLERS) or '.'} Choose from "
                    f"{list(CONTROLLERS)}, or define it as [variants.{label}] with controller = NAME.",
                )
            merged = dict(scenario.controllers.get(controller, {}))
        merged.update(_gain_table_of(controller, gains.get(label, {}), source, ("gains", label)))
        entries.append(ControllerEntry.make(label, controller, merged))
    extra = sorted((set(variants) | set(gains)) - set(names))
    if extra:
        raise source.error(
            ("gains" if extra[0] in gains else "variants",),
            extra[0],
            f"not in controllers = {names}; add it there or remove it.",
        )
    grid = base_axes(scenario)
    grid.update({axis: value for axis, value in values["grid"].items() if value is not None})
    measurement = values["measurement"]
    if measurement is None and scenario.measurement is not None:
        measurement = {
            k: v for k, v in scenario.measurement.items() if k not in ("seed", "position_noise")
        }
    try:
        return SweepSpec(
            name=values["name"] or (path.stem if path else "sweep"),
            description=values["description"],
            scenario=scenario,
            duration=float(duration),
            controllers=tuple(entries),
            grid=grid,
            repeats=values["repeats"],
            seed=values["seed"],
            measurement=measurement,
            source=path,
        )
    except SchemaError:
        raise
    except NnsmcError as e:
        raise SchemaError(f"{path or 'sweep spec'}: {e}", path) from e


def _gain_table_of(
    controller: str, gains: dict[str, Any], source: Source, table: tuple[str, ...]
) -> dict[str, Any]:
    """A sweep's gain table of ``controller``: its constructor's keys and the RATE_SCALES."""
    if controller not in CONTROLLERS:
        raise source.error(
            table[:-1],
            table[-1],
            f"unknown controller {controller!r}; choose one of {list(CONTROLLERS)}.",
        )
    scales = {key: gains[key] for key in RATE_SCALES if key in gains}
    for key, value in scales.items():
        if controller != "nnsmc":
            raise source.error(
                table,
                key,
                f"only the nnsmc controller takes the learning-rate scales {list(RATE_SCALES)}.",
            )
        check_value(value, number(positive=True), source, table, key)
    rest = {key: value for key, value in gains.items() if key not in RATE_SCALES}
    checked = check_gains(controller, rest, source, table) if rest else {}
    return {**checked, **scales}
