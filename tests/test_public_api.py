"""The public surface: star import and __all__."""

from __future__ import annotations

import importlib

import pytest

import nnsmc_pin


def test_star_import_names_exist():
    namespace: dict[str, object] = {}
    exec("from nnsmc_pin import *", namespace)
    missing = [name for name in nnsmc_pin.__all__ if name not in namespace]
    assert not missing
    assert list(nnsmc_pin.__all__) == sorted(nnsmc_pin.__all__)


@pytest.mark.parametrize(
    "package",
    [
        "nnsmc_pin.model",
        "nnsmc_pin.plant",
        "nnsmc_pin.plant.hydraulics",
        "nnsmc_pin.controllers",
        "nnsmc_pin.trajectory",
        "nnsmc_pin.scenario",
        "nnsmc_pin.simulation",
        "nnsmc_pin.studies",
        "nnsmc_pin.metrics",
        "nnsmc_pin.identification",
        "nnsmc_pin.plotting",
        "nnsmc_pin.sweep",
    ],
)
def test_subpackage_star_imports(package):
    module = importlib.import_module(package)
    namespace: dict[str, object] = {}
    exec(f"from {package} import *", namespace)
    assert [name for name in module.__all__ if name not in namespace] == []
    assert list(module.__all__) == sorted(module.__all__)


def test_every_registered_controller_is_exported_by_the_controllers_package():
    """Its class and its builder: the API reference documents the package's ``__all__``."""
    from nnsmc_pin import controllers

    for name, config in controllers.CONTROLLERS.items():
        for built in {config.controller_class, config.build}:
            assert built.__name__ in controllers.__all__, (
                f"{name}: add {built.__name__} to nnsmc_pin/controllers/__init__.py's __all__"
            )
            assert getattr(controllers, built.__name__) is built, name


def test_py_typed_ships():
    root = importlib.resources.files("nnsmc_pin")
    assert (root / "py.typed").is_file()
    assert (root / "scenarios" / "paper-sim.toml").is_file()


def test_the_version_is_the_projects():
    import tomllib
    from pathlib import Path

    import nnsmc_pin
    from nnsmc_pin.version import __version__

    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert nnsmc_pin.__version__ == __version__ == pyproject["project"]["version"]


def test_the_scenario_guide_lists_every_bundled_scenario():
    from pathlib import Path

    from nnsmc_pin.scenario import bundled_scenarios

    guide = Path(__file__).parents[1] / "docs" / "guides" / "scenarios.md"
    text = guide.read_text(encoding="utf-8")
    listed = text[: text.index("are in `src/nnsmc_pin/scenarios/`")]
    missing = [name for name in bundled_scenarios() if f"`{name}`" not in listed]
    assert not missing, f"{guide.name}'s scenario list lacks {missing}"
