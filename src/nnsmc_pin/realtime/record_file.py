"""Record files: a controller step's or a run's kernel record on disk, for C++ without Python.

A user's C++ program (a ros2_control plugin, a vendor's 1 kHz loop, ``examples/controller_loop``)
builds a ``ControllerStep`` from a step record file, and the kernel's plant from a run record
file, by ``nnsmc::load_record`` of the installed library's ``nnsmc/realtime/record_file.hpp``, the
twin of this module, which documents the format: a versioned header, then the record's structs
field by field by name, as their ``NNSMC_FIELDS`` lists declare them. A file written by another
build whose structs differ is refused by the field's name, never read wrong.

A model travels as its Pinocchio text (``pin.Model.saveToString()``) and, when it evaluates by its
generated dynamics, the path and structure key of the compiled library in the cache folder
(:mod:`~nnsmc_pin.simulation.generated_dynamics`): the reader loads it when it is there, else the
model evaluates by Pinocchio's algorithms, and the read says so (a warning here).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from nnsmc_pin.boundary import to_kernel
from nnsmc_pin.exceptions import ConfigurationError, OutputPathError, RecordFileError
from nnsmc_pin.realtime.compiled_step import ControllerStepSpec
from nnsmc_pin.simulation import native
from nnsmc_pin.simulation.compiled_kernel import _IMPORT_ERROR, _core
from nnsmc_pin.simulation.kernel_models import ModelParser
from nnsmc_pin.simulation.resolved_run import SimulationSpec
from nnsmc_pin.user_warnings import warn_user

STEP_KIND = "ControllerStepSpec"
"""The kind (root struct) of a step record file, as its header names it."""
RUN_KIND = "RunSpec"
"""The kind (root struct) of a run record file."""


def export_step(spec: ControllerStepSpec, path: str | os.PathLike[str]) -> Path:
    """Write the step record ``spec`` (e.g. :func:`~.compiled_step.scenario_step_spec`'s) to ``path``.

    C++ reads it back with ``nnsmc::load_record<nnsmc::ControllerStepSpec>(path)`` and builds
    ``nnsmc::ControllerStep`` from it. Returns the path written.

    Raises:
        ConfigurationError: The kernel does not import, or a part has no kernel twin (named).
        OutputPathError: The file cannot be written.
    """
    _require_kernel()
    return _save(to_kernel(spec, _core, ModelParser(spec.dynamics.value)), path)


def export_run(spec: SimulationSpec, path: str | os.PathLike[str]) -> Path:
    """Write the kernel's record of the run ``spec`` (its ``RunSpec``) to ``path``.

    What a C++ program needs to build the kernel's plant as the native engine does: the plant's
    record, the drive (``SampledTorqueDrive.substeps``), the start state, the period and the number
    of periods; and the controller, the reference and the measurement model of the run. Preparing
    it starts the plant, as a run does. Returns the path written.

    Raises:
        ConfigurationError: The kernel cannot run ``spec`` (the reason is named).
        GeneratedDynamicsError: ``dynamics="generated"`` and a model's library does not build.
        OutputPathError: The file cannot be written.
    """
    _require_kernel()
    return _save(native.prepare(spec).native, path)


def load_step_spec(path: str | os.PathLike[str]) -> Any:
    """The kernel's ``ControllerStepSpec`` in the step record file ``path``.

    ``_core.ControllerStep`` takes it, as C++'s ``nnsmc::ControllerStep`` takes what
    ``nnsmc::load_record`` reads.

    Raises:
        RecordFileError: Not a step record file of this build (the message names the field).
    """
    return _load(path, "load_step_spec")


def load_run_spec(path: str | os.PathLike[str]) -> Any:
    """The kernel's ``RunSpec`` in the run record file ``path`` (``_core.simulate_batch`` runs it).

    Raises:
        RecordFileError: Not a run record file of this build (the message names the field).
    """
    return _load(path, "load_run_spec")


def record_kind(path: str | os.PathLike[str]) -> str:
    """The kind of record in ``path``: :data:`STEP_KIND` or :data:`RUN_KIND`, from its header.

    Raises:
        RecordFileError: Not a record file, or of another format version.
    """
    _require_kernel()
    try:
        return str(_core.record_kind(os.fspath(path)))
    except (ValueError, RuntimeError) as e:
        raise RecordFileError(f"{e}.") from e


def _require_kernel() -> None:
    if _IMPORT_ERROR is not None:
        raise ConfigurationError(f"Record files need the compiled kernel: {_IMPORT_ERROR}.")


def _save(record: Any, path: str | os.PathLike[str]) -> Path:
    target = Path(path)
    try:
        _core.save_record(record, os.fspath(target))
    except RuntimeError as e:
        raise OutputPathError(f"{e}; choose a writable path.") from e
    except ValueError as e:
        raise ConfigurationError(f"The record cannot be written: {e}.") from e
    return target


def _load(path: str | os.PathLike[str], reader: str) -> Any:
    _require_kernel()
    try:
        record, notes = getattr(_core, reader)(os.fspath(path))
    except (ValueError, RuntimeError) as e:
        raise RecordFileError(f"{e}.") from e
    if notes:
        warn_user(f"{path}: {'; '.join(notes)}.")
    return record
