"""Shared fixtures: seeded generators, the bundled robot, and figure clean-up."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import ManipulatorParams, RobotModel, load_robot


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20191206)


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    return load_robot()


@pytest.fixture(scope="session")
def params() -> ManipulatorParams:
    return ManipulatorParams()


@pytest.fixture
def close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")
