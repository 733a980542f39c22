"""NNSMC with automatic learning rates: bounded steps, box, dead zones, scale invariance, closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import ConfigurationError, load_scenario
from nnsmc_pin.controllers import (
    AutoLearningRateNNSMC,
    FiniteDifferenceSensitivity,
    NeuralSlidingModeController,
    NNSMCWeights,
    NormalizedGradientAdaptation,
    WeightBox,
    make_controller,
)
from nnsmc_pin.controllers.adaptation import ENCODER_COUNT
from nnsmc_pin.controllers.learning_rate import STEP_FRACTIONS
from nnsmc_pin.controllers.weights import WEIGHT_NAMES
from nnsmc_pin.metrics import tracking_metrics
from nnsmc_pin.simulation.resolved_run import build_plant
from nnsmc_pin.simulation.simulator import simulate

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


@pytest.mark.parametrize("row", range(5))
def test_a_free_weight_crosses_its_fraction_of_the_box_per_second(row):
    """After 1/dt saturated steps a free weight has moved by exactly fraction * (upper - lower).

    Only ``row`` may move (the other fractions are 0), and k2 = 0, so its gradient is the same at
    every step: then r_k = (1 - beta^k) g^2 < g^2 and every step is clipped to the trust region
    (|g| / sqrt(r_k) >= 1 / sqrt(1 - e^-1) = 1.26 after 1 s). e > 0 and s > 0 on every joint, so
    each weight moves up, into the box's interior (the largest move, k1 by 31 of 62.5, stays
    inside). Tolerance: 1000 additions, each rounded by at most ulp(w)/2; the worst is lambda2
    (w ~ 1, moved by 0.075), 1.5e-12 relative, so rtol = 1e-11.
    """
    n = 3
    initial = NNSMCWeights.from_gains(
        np.full(n, 10.0), np.ones(n), np.full(n, 12.5), np.zeros(n), np.full(n, 0.001)
    )
    box = WeightBox.around(initial)
    fractions = np.zeros(5)
    fractions[row] = STEP_FRACTIONS[row]
    adaptation = NormalizedGradientAdaptation(box, DT, step_fractions=fractions)
    e, edot = np.array([0.05, 0.02, 0.03]), np.array([0.1, 0.2, 0.3])
    values = initial.values.copy()
    for _ in range(round(1.0 / DT)):
        adaptation.step_in_place(values, e, edot, np.full(n, 1e-6))
    moved = values - initial.values
    np.testing.assert_allclose(
        moved[row],
        STEP_FRACTIONS[row] * (box.upper[row] - box.lower[row]),
        rtol=1e-11,
        err_msg=f"{WEIGHT_NAMES[row]} after one second of saturated steps",
    )
    others = np.arange(5) != row
    np.testing.assert_array_equal(moved[others], 0.0, err_msg="weights with fraction 0 stay put")


def one_step_cost_gradient(weights, e, edot, sensitivity, offset_input=1.0):
    """Central finite differences of E_i(w) = 1/2 (e_i + S_i (u_i(w) - u_i(w0)))^2. Shape (5, nv).

    The cost the adaptation descends, eq. (24), through the network output u of eq. (19)-(22),
    written out here independently of the library. Joint i's cost depends on joint i's weights
    only, so perturbing a whole row gives every joint's derivative at once. Also returns the
    rounding bound of each row (eps E / h), below which the sign of a difference means nothing.
    """
    w0 = weights.values

    def output(w):
        s = w[0] * e + w[1] * edot
        return -w[2] * s - w[3] * np.tanh(s) - w[4] * offset_input

    u0 = output(w0)

    def cost(w):
        return 0.5 * (e + sensitivity * (output(w) - u0)) ** 2

    numeric, rounding = np.empty_like(w0), np.empty(5)
    for row in range(5):
        h = 1e-5 * np.abs(w0[row]).max()
        plus, minus = w0.copy(), w0.copy()
        plus[row] += h
        minus[row] -= h
        numeric[row] = (cost(plus) - cost(minus)) / (2.0 * h)
        rounding[row] = 10.0 * np.finfo(float).eps * cost(w0).max() / h
    return numeric, rounding


def test_step_follows_the_descent_direction(rng):
    """Every weight outside its dead zone moves against dE/dw of the one-step cost, eq. (35)-(39).

    Checked against central differences of E, not against the law's own gradient.
    """
    initial, adaptation = law()
    checked = 0
    for _ in range(20):
        e, edot = random_errors(rng)
        sensitivity = np.full(3, 1e-6)
        numeric, rounding = one_step_cost_gradient(initial, e, edot, sensitivity)
        active = np.empty((5, 3), dtype=bool)
        active[0:2] = 0.5 * e**2 > adaptation.slope_dead_zone
        active[2:] = 0.5 * e**2 > adaptation.gain_dead_zone
        values = initial.values.copy()
        adaptation.reset()
        adaptation.step_in_place(values, e, edot, sensitivity)
        step = values - initial.values
        # Where the box does not stop it, a weight moves exactly when it is outside its dead zone.
        free = (initial.values > adaptation.box.lower) & (initial.values < adaptation.box.upper)
        np.testing.assert_array_equal(
            step[free] != 0, active[free], err_msg="only weights outside the dead zones move"
        )
        significant = active & (np.abs(numeric) > 10.0 * rounding[:, None])
        np.testing.assert_array_equal(
            np.sign(step[significant]),
            -np.sign(numeric[significant]),
            err_msg="step against the finite-difference dE/dw",
        )
        checked += np.count_nonzero(significant)
    assert checked > 0.9 * 20 * 15, f"only {checked} signs were above rounding"


def test_first_step_of_a_fresh_law_is_the_full_trust_region(rng):
    # r_1 = (1 - beta) g^2, so |g| / sqrt(r_1) = 1 / sqrt(1 - beta) > 1: clipped to max_step.
    initial, adaptation = law()
    e, edot = np.array([0.05, -0.04, 0.03]), np.array([0.1, 0.2, -0.2])  # s != 0
    values = initial.values.copy()
    adaptation.step_in_place(values, e, edot, np.full(3, 1e-6))
    step = np.abs(values - initial.values)
    lower_blocked = values == adaptation.box.lower
    # |w + max_step - w| recovers max_step to ulp(w)/2: at most 1.5e-12 relative (lambda2: w ~ 1,
    # max_step 7.5e-5), hence rtol = 1e-11.
    np.testing.assert_allclose(
        step[~lower_blocked],
        adaptation.max_step[~lower_blocked],
        rtol=1e-11,
        err_msg="first step = max_step",
    )


def test_step_is_invariant_to_the_sensitivity_scale(rng):
    initial, slow = law()
    _, fast = law()
    values_slow, values_fast = initial.values.copy(), initial.values.copy()
    for _ in range(300):
        e, edot = random_errors(rng)
        sensitivity = rng.uniform(1e-7, 1e-5, 3)
        slow.step_in_place(values_slow, e, edot, sensitivity)
        fast.step_in_place(values_fast, e, edot, 1000.0 * sensitivity)
    # Scaling g by c scales sqrt(r) by c; only epsilon = 1e-30 breaks the invariance, and c = 1000
    # (not a power of two) rounds g differently by an ulp per step: over 300 steps that stays
    # below 1e-13 relative, so rtol = 1e-10 is far from any real dependence on the scale.
    np.testing.assert_allclose(values_fast, values_slow, rtol=1e-10, err_msg="scale-free steps")


def test_nothing_moves_inside_the_dead_zones(rng):
    initial, adaptation = law()
    values = initial.values.copy()
    for _ in range(100):
        e = rng.uniform(-0.9, 0.9, 3) * ENCODER_COUNT  # below one count: both dead zones
        changed = adaptation.step_in_place(values, e, rng.normal(size=3), np.full(3, 1e-6))
        assert not changed
    np.testing.assert_array_equal(
        values,
        initial.values,
        err_msg="weights must not move while every error is below one encoder count (dead zones)",
    )
    np.testing.assert_array_equal(
        adaptation.mean_square,
        0.0,
        err_msg="the gradient mean square must stay zero inside the dead zones",
    )


def test_controller_reset_forgets_gradient_history(robot, rng):
    from nnsmc_pin import ReferenceSample

    controller = make_controller("nnsmc_auto", robot, DT)
    assert type(controller) is NeuralSlidingModeController, "a configuration, not a subclass"
    assert controller.name == "nnsmc_auto" == AutoLearningRateNNSMC(robot, DT).name
    assert isinstance(controller.adaptation, NormalizedGradientAdaptation)
    q = np.array([0.1, 0.4, 0.7])
    ref = ReferenceSample(q - 0.05, np.zeros(3), np.zeros(3))
    for k in range(10):
        controller.update(k * DT, q, np.zeros(3), ref, np.zeros(3))
    assert np.any(controller.adaptation.mean_square > 0)
    controller.reset()
    np.testing.assert_array_equal(
        controller.adaptation.mean_square, 0.0, err_msg="reset() must clear the gradient mean square"
    )
    np.testing.assert_array_equal(
        controller.weights.values,
        controller.initial_weights.values,
        err_msg="reset() must restore the initial weights",
    )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"step_fractions": (1.0, 2.0)}, "step_fractions"),
        ({"step_fractions": (-1.0, 0, 0, 0, 0)}, "step_fractions"),
        ({"memory": 0.0}, "memory"),
        ({"memory": "1"}, "memory"),
        ({"memory": True}, "memory"),
        ({"memory": float("nan")}, "memory"),
        ({"step_fractions": "fast"}, "step_fractions"),
        ({"step_fractions": [0.1, 0.1, 0.1, 0.1, float("nan")]}, "step_fractions"),
        ({"gain_dead_zone": "x"}, "gain_dead_zone"),
        ({"slope_dead_zone": True}, "slope_dead_zone"),
        ({"offset_input": float("nan")}, "offset_input"),
    ],
)
def test_bad_parameters(robot, kwargs, match):
    # From the class itself: make_controller would turn a raw TypeError into a ConfigurationError.
    with pytest.raises(ConfigurationError, match=match):
        AutoLearningRateNNSMC(robot, DT, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt": "1e-3"}, "dt"),
        ({"dt": True}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"epsilon": 0.0}, "epsilon"),
        ({"epsilon": "1e-30"}, "epsilon"),
    ],
)
def test_bad_law_parameters(kwargs, match):
    initial, _ = law()
    arguments = {"box": WeightBox.around(initial), "dt": DT, **kwargs}
    with pytest.raises(ConfigurationError, match=match):
        NormalizedGradientAdaptation(**arguments)


def test_controller_is_the_nnsmc_composed_with_the_normalized_law(robot, rng):
    """nnsmc_auto is NeuralSlidingModeController(adaptation=NormalizedGradientAdaptation(...))."""
    from nnsmc_pin import ReferenceSample

    auto = AutoLearningRateNNSMC(robot, DT)
    assert not hasattr(auto.adaptation, "learning_rates"), "no fake learning rates"
    law = NormalizedGradientAdaptation(WeightBox.around(auto.initial_weights), DT)
    composed = NeuralSlidingModeController(robot, DT, adaptation=law)
    for k in range(20):
        q = rng.uniform(-1.0, 1.0, 3)
        ref = ReferenceSample(q - 0.05 * rng.normal(size=3), rng.normal(size=3), np.zeros(3))
        v = rng.normal(size=3)
        for controller in (auto, composed):
            controller.update(k * DT, q, v, ref, controller.torque(k * DT, q, v, ref))
    np.testing.assert_array_equal(
        auto.weights.values,
        composed.weights.values,
        err_msg="AutoLearningRateNNSMC weights against NNSMC + NormalizedGradientAdaptation",
    )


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
