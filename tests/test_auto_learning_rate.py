"""NNSMC with automatic learning rates: bounded steps, box, dead zones, scale invariance, closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import ConfigurationError, load_scenario
from nnsmc_pin.controllers import (
    AutoLearningRateNNSMC,
    FiniteDifferenceSensitivity,
    NNSMCWeights,
    NormalizedGradientAdaptation,
    WeightBox,
    make_controller,
)
from nnsmc_pin.controllers.adaptation import ENCODER_COUNT, WEIGHT_NAMES
from nnsmc_pin.controllers.learning_rate import STEP_FRACTIONS
from nnsmc_pin.metrics import tracking_metrics
from nnsmc_pin.simulation.simulator import build_plant, simulate

DT = 1e-3
PAYLOAD_TIME = 10.0  # [s], paper-exp


def law(n=3, **kwargs):
    initial = NNSMCWeights.from_gains(
        np.full(n, 10.0), np.ones(n), np.full(n, 12.5), np.full(n, 0.005), np.full(n, 0.001)
    )
    box = WeightBox.around(initial)
    return initial, NormalizedGradientAdaptation(box, DT, **kwargs)


def random_errors(rng, n=3, scale=0.05):
    return rng.normal(scale=scale, size=n), rng.normal(scale=10 * scale, size=n)


@pytest.mark.parametrize("seed", range(3))
def test_step_is_bounded_and_weights_stay_in_the_box(seed):
    rng = np.random.default_rng(seed)
    initial, adaptation = law()
    values = initial.values.copy()
    for _ in range(2000):
        # Adversarial: errors over six orders of magnitude and sensitivities of either scale.
        e, edot = random_errors(rng, scale=10.0 ** rng.uniform(-4, 2))
        sensitivity = 10.0 ** rng.uniform(-8, -2, 3)
        before = values.copy()
        adaptation.step_in_place(values, e, edot, sensitivity)
        assert np.all(np.abs(values - before) <= adaptation.max_step * (1 + 1e-12)), "trust region"
        assert np.all(values >= adaptation.box.lower) and np.all(values <= adaptation.box.upper)
        assert np.all(np.isfinite(adaptation.effective_learning_rates()))


def test_max_step_is_the_fraction_of_the_box_per_second():
    initial, adaptation = law()
    box = adaptation.box
    expected = np.asarray(STEP_FRACTIONS)[:, None] * (box.upper - box.lower) * DT
    np.testing.assert_allclose(adaptation.max_step, expected)


def test_step_follows_the_descent_direction(rng):
    initial, adaptation = law()
    for _ in range(20):
        e, edot = random_errors(rng)
        sensitivity = np.full(3, 1e-6)
        values = initial.values.copy()
        descent = -adaptation.gradient(initial, e, edot, sensitivity) * adaptation.active(e)
        adaptation.reset()
        adaptation.step_in_place(values, e, edot, sensitivity)
        step = values - initial.values
        moved = np.abs(step) > 0
        # Where the box does not stop it, every weight moves along -dE/dw, eq. (35)-(39).
        free = (initial.values > adaptation.box.lower) & (initial.values < adaptation.box.upper)
        np.testing.assert_array_equal(np.sign(step[moved]), np.sign(descent[moved]))
        assert np.all(moved[free] == (descent[free] != 0)), "only nonzero gradients move weights"


def test_first_step_of_a_fresh_law_is_the_full_trust_region(rng):
    # r_1 = (1 - beta) g^2, so |g| / sqrt(r_1) = 1 / sqrt(1 - beta) > 1: clipped to max_step.
    initial, adaptation = law()
    e, edot = np.array([0.05, -0.04, 0.03]), np.array([0.1, 0.2, -0.2])  # s != 0
    values = initial.values.copy()
    adaptation.step_in_place(values, e, edot, np.full(3, 1e-6))
    step = np.abs(values - initial.values)
    lower_blocked = values == adaptation.box.lower
    np.testing.assert_allclose(step[~lower_blocked], adaptation.max_step[~lower_blocked], rtol=1e-12)


def test_step_is_invariant_to_the_sensitivity_scale(rng):
    initial, slow = law()
    _, fast = law()
    values_slow, values_fast = initial.values.copy(), initial.values.copy()
    for _ in range(300):
        e, edot = random_errors(rng)
        sensitivity = rng.uniform(1e-7, 1e-5, 3)
        slow.step_in_place(values_slow, e, edot, sensitivity)
        fast.step_in_place(values_fast, e, edot, 1000.0 * sensitivity)
    # Scaling g by c scales sqrt(r) by c; only epsilon = 1e-30 breaks the invariance.
    np.testing.assert_allclose(values_fast, values_slow, rtol=1e-10, err_msg="scale-free steps")


def test_nothing_moves_inside_the_dead_zones(rng):
    initial, adaptation = law()
    values = initial.values.copy()
    for _ in range(100):
        e = rng.uniform(-0.9, 0.9, 3) * ENCODER_COUNT  # below one count: both dead zones
        changed = adaptation.step_in_place(values, e, rng.normal(size=3), np.full(3, 1e-6))
        assert not changed
    np.testing.assert_array_equal(values, initial.values)
    np.testing.assert_array_equal(adaptation.mean_square, 0.0)


def test_controller_reset_forgets_gradient_history(robot, rng):
    from nnsmc_pin import ReferenceSample

    controller = make_controller("nnsmc_auto", robot, DT)
    assert isinstance(controller, AutoLearningRateNNSMC)
    assert isinstance(controller.adaptation, NormalizedGradientAdaptation)
    q = np.array([0.1, 0.4, 0.7])
    ref = ReferenceSample(q - 0.05, np.zeros(3), np.zeros(3))
    for k in range(10):
        controller.update(k * DT, q, np.zeros(3), ref, np.zeros(3))
    assert np.any(controller.adaptation.mean_square > 0)
    controller.reset()
    np.testing.assert_array_equal(controller.adaptation.mean_square, 0.0)
    np.testing.assert_array_equal(controller.weights.values, controller.initial_weights.values)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"step_fractions": (1.0, 2.0)}, "step_fractions"),
        ({"step_fractions": (-1.0, 0, 0, 0, 0)}, "step_fractions"),
        ({"memory": 0.0}, "memory"),
    ],
)
def test_bad_parameters(robot, kwargs, match):
    with pytest.raises(ConfigurationError, match=match):
        make_controller("nnsmc_auto", robot, DT, **kwargs)


@pytest.fixture(scope="module")
def paper_exp_runs():
    from nnsmc_pin import load_robot

    scenario = load_scenario("paper-exp")
    robot = load_robot(scenario.robot)
    plant = build_plant(scenario, robot)
    runs = {}
    for label, sensitivity, frozen in (
        ("auto", None, False),
        ("auto_fd", FiniteDifferenceSensitivity(3), False),
        ("frozen", None, True),
    ):
        controller = AutoLearningRateNNSMC(robot, scenario.dt, sensitivity=sensitivity)
        runs[label] = simulate(
            scenario, controller, plant=plant, duration=14.0, freeze_adaptation=frozen
        )
    return runs, controller


@pytest.mark.parametrize("label", ["auto", "auto_fd"])
def test_auto_rates_reduce_the_payload_error(paper_exp_runs, label):
    runs, _ = paper_exp_runs
    adapted = tracking_metrics(runs[label], PAYLOAD_TIME).rmse
    frozen = tracking_metrics(runs["frozen"], PAYLOAD_TIME).rmse
    # Measured over [10, 14) s: auto [1.0e-3, 1.3e-2, 2.6e-3], auto_fd [1.0e-3, 2.0e-2, 2.6e-3],
    # frozen [1.2e-3, 4.2e-2, 1.3e-2] rad: the same defaults serve both sensitivities.
    assert np.all(adapted[1:] < 0.6 * frozen[1:]), f"{label} {adapted} vs frozen {frozen}"
    assert adapted[0] < 1.1 * frozen[0], f"{label} {adapted} vs frozen {frozen}"


def test_closed_loop_weights_stay_in_the_box_and_move_boundedly(paper_exp_runs):
    runs, controller = paper_exp_runs
    box, max_step = controller.adaptation.box, controller.adaptation.max_step
    weights = np.stack([runs["auto"].gains[name] for name in WEIGHT_NAMES], axis=1)  # (T, 5, nv)
    assert np.all(weights >= box.lower - 1e-12) and np.all(weights <= box.upper + 1e-12)
    assert np.all(np.abs(np.diff(weights, axis=0)) <= max_step * (1 + 1e-9))
    assert np.any(weights[-1] != weights[0]), "the weights must adapt"
