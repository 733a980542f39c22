"""The public surface: star import and __all__."""

from __future__ import annotations

import importlib

import nnsmc_pin


def test_star_import_names_exist():
    namespace: dict[str, object] = {}
    exec("from nnsmc_pin import *", namespace)
    missing = [name for name in nnsmc_pin.__all__ if name not in namespace]
    assert not missing
    assert list(nnsmc_pin.__all__) == sorted(nnsmc_pin.__all__)


def test_py_typed_ships():
    root = importlib.resources.files("nnsmc_pin")
    assert (root / "py.typed").is_file()
    assert (root / "scenarios" / "paper-sim.toml").is_file()
