"""The paper's comparison (Section 4 and 5.2), reproduced honestly on our plant.

Full 40 s paper-sim runs: about 20 s for the three controllers on this machine.
"""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import load_scenario
from nnsmc_pin.controllers.adaptation import NNSMCWeights, WeightBox
from nnsmc_pin.metrics import metric_windows, tracking_metrics
from nnsmc_pin.simulation.experiment import run_comparison

pytestmark = pytest.mark.slow


def _rmse_after(result):
    start, stop = metric_windows(result)["after"]
    return tracking_metrics(result, start, stop).rmse


@pytest.fixture(scope="module")
def paper_sim():
    # On the native engine, which tests/test_native.py holds equal to the Python loop.
    return run_comparison(load_scenario("paper-sim"), ["pd", "smc", "nnsmc"], engine="native")


def test_after_the_payload_nnsmc_beats_smc_beats_pd_on_every_joint(paper_sim):
    """Section 4's claim. Measured [deg]: PD 0.28/66/9.6, SMC 0.081/3.4/0.52, NNSMC 0.044/0.32/0.069."""
    pd, smc, nnsmc = (_rmse_after(paper_sim[name]) for name in ("pd", "smc", "nnsmc"))
    assert np.all(nnsmc < smc), f"NNSMC {np.rad2deg(nnsmc)} vs SMC {np.rad2deg(smc)} deg"
    assert np.all(smc < pd), f"SMC {np.rad2deg(smc)} vs PD {np.rad2deg(pd)} deg"


def test_before_the_payload_nnsmc_stays_at_smc_level(paper_sim):
    """Without the payload the errors sit mostly in the dead zones: NNSMC barely adapts."""
    for name in ("smc", "nnsmc"):
        assert np.all(np.abs(paper_sim[name].error[: len(paper_sim[name].t) // 2]) < np.deg2rad(0.05))


def test_nnsmc_weights_stay_bounded_and_positive(paper_sim):
    gains = paper_sim["nnsmc"].gains
    names = ("lambda1", "lambda2", "k1", "k2", "k3")
    box = WeightBox.around(NNSMCWeights.from_gains(*(gains[n][0] for n in names)))
    for k in range(0, len(paper_sim["nnsmc"].t), 250):
        assert box.contains(NNSMCWeights.from_gains(*(gains[n][k] for n in names))), k
    assert np.all(gains["lambda_eqv"] > 0)


def test_paper_exp_runs_and_says_where_nnsmc_loses():
    """Section 5.2: NNSMC starts from gains ten times below Table 2's, SMC keeps Table 2's.

    Honest result after the payload [deg]: SMC 0.19/2.7/0.76, NNSMC 0.29/0.63/0.14. NNSMC wins on
    joints 2 and 3 but loses on joint 1: its error, and so its gradient (proportional to e^2), is
    the smallest, and after 20 s its weights are still below Table 2's (lambda1 5.1 vs 10, k1 11.5
    vs 12.5). The paper reports NNSMC best on every joint.
    """
    results = run_comparison(load_scenario("paper-exp"), ["smc", "nnsmc"], engine="native")
    smc, nnsmc = _rmse_after(results["smc"]), _rmse_after(results["nnsmc"])
    assert np.all(nnsmc[1:] < smc[1:]), f"{np.rad2deg(nnsmc)} vs {np.rad2deg(smc)}"
    assert nnsmc[0] > smc[0], "joint 1 now beats SMC: update the README and this test"
