"""Locate the data files that ship with the package (URDFs, scenarios)."""

from __future__ import annotations

import importlib.util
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


def compiled_root() -> Path:
    """The folder the compiled parts are installed in: the one holding ``nnsmc_pin._core``.

    In a wheel that is the package's folder; in an editable install, the build's, where CMake
    installed the kernel library, its headers and its config beside the module (the module finds
    the library there, by its RPATH ``$ORIGIN/lib``). Found without importing the module.
    """
    found = importlib.util.find_spec("nnsmc_pin._core")
    if found is not None and found.origin:
        return Path(found.origin).resolve().parent
    return _PACKAGE_ROOT


def cmake_dir() -> Path:
    """Folder of the C++ library's CMake package config (``nnsmc_pinConfig.cmake``).

    ``find_package(nnsmc_pin CONFIG REQUIRED)`` reads it when CMake is given
    ``-Dnnsmc_pin_DIR=<this folder>``; the config defines the imported target ``nnsmc_pin::kernel``
    (``lib/libnnsmc_kernel.so``, the headers of :func:`include_dir`, C++17 and the Pinocchio of
    the ``pin`` wheel beside this package). ``python -m nnsmc_pin --cmake-dir`` prints it. An
    install builds it; a source tree on ``PYTHONPATH`` has none.
    """
    return compiled_root() / "lib" / "cmake" / "nnsmc_pin"


def cmake_prefix() -> Path:
    """The package's folder as a CMake prefix: a ``CMAKE_PREFIX_PATH`` entry that finds the config."""
    return compiled_root()


def include_dir() -> Path:
    """Folder of the kernel's C++ headers (``nnsmc/...``, as ``src/cpp/nnsmc`` in the repository)."""
    return compiled_root() / "include"
