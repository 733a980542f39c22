"""The paper's comparison (Section 4 and 5.2), reproduced honestly on our plant.

Full 40 s paper-sim runs: about 20 s for the three controllers on this machine.
"""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.adaptation import default_learning_rates
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.controllers.weights import NNSMCWeights, WeightBox
from nnsmc_pin.metrics import metric_windows, tracking_metrics
from nnsmc_pin.simulation.resolved_run import build_plant, resolve_run
from nnsmc_pin.simulation.simulator import execute_many
from nnsmc_pin.studies.experiment import controller_options, run_comparison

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


WEIGHTS = ("lambda1", "lambda2", "k1", "k2", "k3")


def test_nnsmc_weights_hold_before_the_payload_and_adapt_after(paper_sim):
    """The dead zones hold the weights at Table 2's until the payload; then the gains rise.

    Measured K = k1 at 40 s [N m s/rad]: 12.8 / 75 / 51 from 12.5 / 15 / 12.5. The gains of joints
    2 and 3 grow several times and joint 1's hardly moves; Section 4 says the opposite ("the
    robust gains of these joints [2 and 3] did not change much").
    """
    result = paper_sim["nnsmc"]
    payload_time = result.payload_step_time
    before = result.t < payload_time
    for name in WEIGHTS:
        values = result.gains[name]
        np.testing.assert_array_equal(
            values[before],
            np.broadcast_to(values[0], values[before].shape),
            err_msg=f"NNSMC {name} must hold its initial value until the payload at {payload_time} s",
        )
    initial, final = result.gains["k1"][0], result.gains["k1"][-1]
    assert np.all(final[1:] > 2.0 * initial[1:]), f"k1 {initial} -> {final}: joints 2, 3 did not adapt"
    assert abs(final[0] - initial[0]) < 0.1 * initial[0], f"k1 {initial} -> {final}: joint 1 moved"


def test_nnsmc_slopes_converge_inside_their_box(paper_sim):
    """Section 4: lambda_e and lambda_de "converged and remained at the value".

    The slope weights are never clipped by the box (the gradient sets them, not our bounds; k2 of
    joints 2 and 3 does sit on its bound), and they move at most half as much in the last 5 s as
    in the 5 s after the payload. Measured for lambda1 of joint 2: +8.5 then +0.94 [1/s].
    """
    result = paper_sim["nnsmc"]
    t, gains = result.t, result.gains
    box = WeightBox.around(NNSMCWeights.from_gains(*(gains[name][0] for name in WEIGHTS)))
    payload_time = result.payload_step_time
    early = (t >= payload_time) & (t < payload_time + 5.0)
    late = t >= t[-1] - 5.0
    for row, name in enumerate(("lambda1", "lambda2")):
        values = gains[name]
        assert np.all((values > box.lower[row]) & (values < box.upper[row])), (
            f"{name} reached its box [{box.lower[row]}, {box.upper[row]}]"
        )
        early_change, late_change = np.ptp(values[early], axis=0), np.ptp(values[late], axis=0)
        assert np.all(late_change <= 0.5 * early_change), (
            f"{name} still moves: {late_change} in the last 5 s vs {early_change} after the payload"
        )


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


def _nnsmc_with_scaled_learning_rates(scenario_name, scales):
    """After-payload RMSE [rad] of NNSMC on a scenario with its learning rates times each scale."""
    scenario = load_scenario(scenario_name)
    robot = load_robot(scenario.robot)
    options = controller_options(scenario, "nnsmc")
    rates = options.pop("learning_rates", None)
    rates = default_learning_rates(scenario.dt, robot.nv) if rates is None else np.asarray(rates)
    specs = [
        resolve_run(
            scenario,
            make_controller(
                "nnsmc",
                scenario.nominal_robot(robot),
                scenario.dt,
                learning_rates=rates * scale,
                **options,
            ),
            plant=build_plant(scenario, robot),
        )
        for scale in scales
    ]
    return [_rmse_after(result) for result in execute_many(specs, "native", 2)]


def test_remark_4_the_bench_wants_smaller_learning_rates_than_the_torque_sources():
    """Remark 4: "due to the modeling error, the learning rates were scaled in comparison with the
    simulation". On the bench, rates x 0.3 track joints 2-3 better than the unscaled ones (their
    gains then stay below the box's bounds and chatter less than the 20 Hz inner loop can pass); on
    paper-exp's torque sources the unscaled rates are better on every joint. Measured [deg] after
    the payload, x (0.3, 1): bench 0.31/0.85/0.75 and 0.24/1.67/3.28; paper-exp 0.46/1.15/0.24 and
    0.29/0.63/0.14. The factor was read off a scan (0.01 to 3), not fitted to the plant.
    """
    bench_scaled, bench = _nnsmc_with_scaled_learning_rates("paper-bench", (0.3, 1.0))
    assert np.all(bench_scaled[1:] < 0.8 * bench[1:]), (
        f"{np.rad2deg(bench_scaled)} vs {np.rad2deg(bench)}"
    )
    exp_scaled, exp = _nnsmc_with_scaled_learning_rates("paper-exp", (0.3, 1.0))
    assert np.all(exp < exp_scaled), f"{np.rad2deg(exp)} vs {np.rad2deg(exp_scaled)}"
