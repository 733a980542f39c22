"""Locate the data files that ship with the package (URDFs, scenarios)."""

from __future__ import annotations

from pathlib import Path

_PACKAGE_ROOT = Path(__file__).resolve().parent


def urdf_dir() -> Path:
    """Folder of the bundled URDF files.

    In an installed wheel the files live in ``nnsmc_pin/urdf``. In a source checkout (an editable
    install, or ``PYTHONPATH=src``) they are the repository's top-level ``urdf/`` folder.
    """
    installed = _PACKAGE_ROOT / "urdf"
    if installed.is_dir():
        return installed
    return _PACKAGE_ROOT.parents[1] / "urdf"


def bundled_urdf(name: str = "manipulator_3dof") -> Path:
    """Path of a bundled URDF by its stem, e.g. ``"manipulator_3dof"``."""
    return urdf_dir() / f"{name}.urdf"


def scenario_dir() -> Path:
    """Folder of the bundled scenario TOML files."""
    return _PACKAGE_ROOT / "scenarios"
