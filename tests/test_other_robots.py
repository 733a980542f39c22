"""SMC and NNSMC on robots from example-robot-data: bounded error, no divergence, gains in the box."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import load_scenario
from nnsmc_pin.studies.experiment import run_controller

pytest.importorskip("example_robot_data")


@pytest.fixture(scope="module", params=["ur5", "panda"])
def runs(request):
    scenario = load_scenario(f"{request.param}-sim")
    # 12 s: the payload is attached at 10 s, so both windows are covered.
    return scenario, {name: run_controller(scenario, name, duration=12.0) for name in ("smc", "nnsmc")}


def test_tracking_error_is_bounded(runs):
    scenario, results = runs
    for name, result in results.items():
        worst = np.abs(result.error).max(axis=0)
        # The joints swing by +-15..17 deg. The unknown payload costs the Panda's light wrist (joint 6,
        # K = 1.09 N m s/rad against ~1 N m of payload gravity) about 6 deg under SMC.
        assert np.all(worst < np.deg2rad(10.0)), (
            f"{scenario.name} {name}: max |e| {np.rad2deg(worst)} deg"
        )
        assert np.all(np.isfinite(result.tau))


def test_nnsmc_gains_stay_in_their_box(runs):
    scenario, results = runs
    from nnsmc_pin.controllers.weights import NNSMCWeights, WeightBox

    gains = results["nnsmc"].gains
    initial = NNSMCWeights.from_gains(
        *(gains[key][0] for key in ("lambda1", "lambda2", "k1", "k2", "k3"))
    )
    box = WeightBox.around(initial)
    for k in range(0, len(results["nnsmc"].t), 500):
        weights = NNSMCWeights.from_gains(
            *(gains[key][k] for key in ("lambda1", "lambda2", "k1", "k2", "k3"))
        )
        assert box.contains(weights), (
            f"{scenario.name}: weights left the box at t = {results['nnsmc'].t[k]}"
        )
