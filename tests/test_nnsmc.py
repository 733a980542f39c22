"""NNSMC: update laws against finite-difference gradients, dead zones, the box, state handling."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import ConfigurationError, ReferenceSample
from nnsmc_pin.controllers import (
    FiniteDifferenceSensitivity,
    GradientAdaptation,
    ModelSensitivity,
    NeuralSlidingModeController,
    NNSMCWeights,
    PlantSensitivity,
    SlidingModeController,
    WeightBox,
    default_learning_rates,
)
from nnsmc_pin.controllers.adaptation import (
    ADAPTATION_RATES,
    ENCODER_COUNT,
    GAIN_DEAD_ZONE,
    SLOPE_DEAD_ZONE,
)
from nnsmc_pin.controllers.gradient import descent_step
from nnsmc_pin.controllers.weights import WEIGHT_NAMES

DT = 1e-3


def wide_box(n: int) -> WeightBox:
    """A box no test step reaches, so projection does not interfere with gradient checks."""
    lower = np.full((5, n), 1e-6)
    lower[2:] = 0.0
    return WeightBox(lower, np.full((5, n), 1e6))


def random_weights(rng, n):
    return NNSMCWeights(
        np.array(
            [
                rng.uniform(5.0, 20.0, n),
                rng.uniform(0.5, 2.0, n),
                rng.uniform(5.0, 20.0, n),
                rng.uniform(0.1, 2.0, n),
                rng.uniform(0.1, 2.0, n),
            ]
        )
    )


def adaptive(robot, rates=None, **kwargs) -> NeuralSlidingModeController:
    kwargs.setdefault("gain_dead_zone", 0.0)
    kwargs.setdefault("slope_dead_zone", 0.0)
    kwargs.setdefault("box", wide_box(robot.nv))
    return NeuralSlidingModeController(
        robot, DT, learning_rates=np.ones(5) if rates is None else rates, **kwargs
    )


class ConstantSensitivity(PlantSensitivity):
    name = "constant"

    def __init__(self, value):
        self.value = np.asarray(value, dtype=float)

    def sensitivity(self, q):
        return self.value.copy()


def state(rng, n, error_scale=0.05):
    q = rng.uniform(-1.0, 1.0, n)
    v = rng.normal(size=n)
    ref = ReferenceSample(
        q - error_scale * rng.normal(size=n), v - rng.normal(size=n), rng.normal(size=n)
    )
    return q, v, ref


def test_torque_is_model_part_plus_network_output(robot, rng):
    """The decomposition the gradient test relies on: tau = model(lambda_eqv) + u(w), eq. (14), (22)."""
    controller = NeuralSlidingModeController(robot, DT)
    for _ in range(20):
        controller.weights = random_weights(rng, 3)
        q, v, ref = state(rng, 3)
        w = controller.weights
        e, edot = q - ref.q, v - ref.v
        lam = w.lambda1 / w.lambda2
        expected = (
            robot.coriolis_matrix(q, v) @ (ref.v - lam * e)
            + robot.gravity(q)
            + robot.mass_matrix(q) @ (ref.a - lam * edot)
        )
        s = w.lambda1 * e + w.lambda2 * edot
        expected += -w.k1 * s - w.k2 * np.tanh(s) - w.k3 * 1.0
        # Two RNEA calls against explicit M, C, G: rounding ~1e-13 relative of |tau| ~ 10-100 N m;
        # any wrong term is O(1), so 1e-10 is strict and safe.
        np.testing.assert_allclose(
            controller.torque(0.0, q, v, ref),
            expected,
            rtol=1e-10,
            atol=1e-10,
            err_msg="torque, eq. (14) + (22)",
        )
        np.testing.assert_allclose(
            controller.model_torque(q, v, ref, lam) + controller.network_output(w, e, edot),
            expected,
            rtol=1e-10,
            atol=1e-10,
            err_msg="model_torque + network_output",
        )


def expected_torque(robot, weights, q, v, ref, offset_input=1.0):
    """Eq. (14) with lambda_eqv = lambda1 / lambda2 and the network output, eq. (22)."""
    e, edot = q - ref.q, v - ref.v
    lam = weights.lambda1 / weights.lambda2
    s = weights.lambda1 * e + weights.lambda2 * edot
    return (
        robot.coriolis_matrix(q, v) @ (ref.v - lam * e)
        + robot.gravity(q)
        + robot.mass_matrix(q) @ (ref.a - lam * edot)
        - weights.k1 * s
        - weights.k2 * np.tanh(s)
        - weights.k3 * offset_input
    )


@pytest.mark.parametrize("row", range(5))
def test_torque_sees_weights_edited_in_place(robot, rng, row):
    """Editing one weight in place changes the torque as the closed form says, whichever weight.

    lambda1, lambda2 enter through lambda_eqv and k3 through the offset term: a cache of either
    would leave the torque on the old weights. Tolerance as in the test above.
    """
    controller = NeuralSlidingModeController(robot, DT)
    q, v, ref = state(rng, 3)
    controller.torque(0.0, q, v, ref)  # whatever a first call may cache
    controller.weights.values[row] *= 1.5
    expected = expected_torque(robot, controller.weights, q, v, ref)
    np.testing.assert_allclose(
        controller.torque(0.0, q, v, ref),
        expected,
        rtol=1e-10,
        atol=1e-10,
        err_msg=f"torque after editing {WEIGHT_NAMES[row]} in place",
    )
    before = expected_torque(robot, controller.initial_weights, q, v, ref)
    assert np.all(np.abs(expected - before) > 1e-6), "the edit must change the torque"


def test_nnsmc_with_table2_initial_weights_equals_smc_plus_offset(robot, rng):
    """Remark 3: initialized like SMC (lambda1 = lambda, lambda2 = 1, k1 = K, k2 = alpha)."""
    nnsmc, smc = NeuralSlidingModeController(robot, DT), SlidingModeController(robot, DT)
    q, v, ref = state(rng, 3)
    # The same model terms; lambda_eqv = lambda / 1 and s = 1 (e' + lambda e) are exact, so only
    # the summation order differs: a few ulps of |tau| < 100 N m.
    np.testing.assert_allclose(
        nnsmc.torque(0.0, q, v, ref),
        smc.torque(0.0, q, v, ref) - 0.001,
        rtol=1e-12,
        atol=1e-12,
        err_msg="NNSMC at Table 2 = SMC - k3 K_o",
    )


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("kind", ["model", "constant"])
@pytest.mark.parametrize("path", ["network", "full"])
def test_every_update_law_is_descent_on_one_step_cost(robot, seed, kind, path):
    """Each of the five laws (35)-(39) equals eta * (-dE_i/dw_i) by central differences.

    One-step plant: q+(w) = q + dt v + S tau(w), with S the sensitivity the controller uses (the
    default model one, or an O(1) constant that makes the check well conditioned), held fixed,
    and tau(w) = model part + u(w). With ``gradient_path="network"`` the model part is held at the
    current lambda_eqv (the paper backpropagates through the network output only); with
    ``"full"`` it is the controller's own feed-forward at lambda_eqv(w) = lambda1 / lambda2, so
    the slopes' derivatives run through both paths. The target is chosen so that at the current
    weights the predicted error equals the measured e, i.e.
    E_i = 1/2 (q+_i(w) - q+_i(w0) + e_i)^2, the cost the paper attributes to the current torque.

    Tolerance: truncation of the central difference is ~(h/w)^2 = 1e-10 relative; rounding is
    about eps E / h, which is the absolute tolerance (it dominates with the model's S ~ 1e-7).
    rtol = 1e-6 still catches any wrong factor (K_o = 1.7 here, a sign, the tanh derivative).
    """
    rng = np.random.default_rng(seed)
    n = robot.nv
    sensitivity_object = ConstantSensitivity(rng.uniform(0.2, 2.0, n)) if kind == "constant" else None
    controller = adaptive(
        robot,
        rates=rng.uniform(0.5, 2.0, (5, n)),
        sensitivity=sensitivity_object,
        offset_input=1.7,
        gradient_path=path,
    )
    controller.weights = random_weights(rng, n)
    q, v, ref = state(rng, n)
    w0 = controller.weights.copy()
    e, edot = q - ref.q, v - ref.v
    sensitivity = controller.sensitivity.sensitivity(q)
    held = controller.model_torque(q, v, ref, w0.lambda_eqv)

    def torque(values):
        weights = NNSMCWeights(values)
        model = controller.model_torque(q, v, ref, weights.lambda_eqv) if path == "full" else held
        return model + controller.network_output(weights, e, edot)

    tau0 = torque(w0.values)
    np.testing.assert_allclose(
        tau0, controller.torque(0.0, q, v, ref), rtol=1e-12, atol=1e-12, err_msg="tau(w0)"
    )

    def cost(values):
        # q+(w) - target = (q+(w) - q+(w0)) + e, with q+(w) - q+(w0) = S (tau(w) - tau(w0)) written
        # out, because S tau ~ 1e-7 rad vanishes in rounding next to q ~ 1 rad.
        predicted_error = e + sensitivity * (torque(values) - tau0)
        return 0.5 * predicted_error**2

    numeric = np.empty((5, n))
    rounding = np.empty(5)
    for row in range(5):
        step = 1e-5 * np.abs(w0.values[row]).max()
        # One joint at a time: through the feed-forward, joint j's slopes move every tau_i.
        for i in range(n):
            plus, minus = w0.values.copy(), w0.values.copy()
            plus[row, i] += step
            minus[row, i] -= step
            numeric[row, i] = (cost(plus)[i] - cost(minus)[i]) / (2.0 * step)  # E_i, w_i
        rounding[row] = 10.0 * np.finfo(float).eps * cost(w0.values).max() / step

    tau = controller.torque(0.0, q, v, ref)
    controller.update(0.0, q, v, ref, tau)
    direction = (controller.weights.values - w0.values) / controller.adaptation.learning_rates
    feedforward = controller.slope_feedforward(q, v, ref) if path == "full" else None
    descent = descent_step(
        w0.values, e, edot, sensitivity, controller.offset_input, slope_feedforward=feedforward
    )
    for row, name in enumerate(WEIGHT_NAMES):
        np.testing.assert_allclose(
            descent[row],
            -numeric[row],
            rtol=1e-6,
            atol=rounding[row],
            err_msg=f"descent_step, the one gradient, is not -dE/d{name} ({kind} sensitivity)",
        )
        np.testing.assert_allclose(
            direction[row],
            -numeric[row],
            rtol=1e-6,
            atol=rounding[row],
            err_msg=f"update of {name} is not -eta dE/d{name} ({kind} sensitivity)",
        )
        np.testing.assert_allclose(
            controller.adaptation.gradient(
                w0,
                e,
                edot,
                sensitivity,
                controller.slope_feedforward(q, v, ref),
                offset_input=controller.offset_input,
            )[row],
            numeric[row],
            rtol=1e-6,
            atol=rounding[row],
            err_msg=f"GradientAdaptation.gradient, {name}",
        )
    assert np.all(np.abs(direction) > 10 * rounding[:, None]), "gradients too small to test anything"
    if path == "full":  # the second path is not negligible here, so the check has teeth
        network = controller.adaptation.gradient(
            w0, e, edot, sensitivity, np.zeros(n), offset_input=controller.offset_input
        )
        assert np.all(np.abs(network[:2] - numeric[:2]) > 1e-3 * np.abs(numeric[:2])), path


def test_slope_feedforward_is_the_model_torques_derivative(robot, rng):
    """``f_i = dtau_ff_i/dlambda_i`` of ComputedTorque against central differences of the RNEA
    feed-forward ``M (a - lambda e') + C (v - (e' + lambda e)) + G``; truncation ~(h/lambda)^2."""
    controller = adaptive(robot, gradient_path="full")
    for _ in range(4):
        q, v, ref = state(rng, robot.nv)
        lambda_eqv = rng.uniform(2.0, 20.0, robot.nv)
        numeric = np.empty(robot.nv)
        for i in range(robot.nv):
            h = 1e-6 * lambda_eqv[i]
            plus, minus = lambda_eqv.copy(), lambda_eqv.copy()
            plus[i] += h
            minus[i] -= h
            difference = controller.model_torque(q, v, ref, plus) - controller.model_torque(
                q, v, ref, minus
            )
            numeric[i] = difference[i] / (2.0 * h)
        np.testing.assert_allclose(
            controller.slope_feedforward(q, v, ref), numeric, rtol=1e-7, atol=1e-9, err_msg="f"
        )


def test_full_gradient_needs_the_slope_feedforward_and_a_known_path(robot, rng):
    box = wide_box(robot.nv)
    law = GradientAdaptation(np.ones(5), 0.0, 0.0, box, gradient_path="full")
    q, v, ref = state(rng, robot.nv)
    with pytest.raises(ConfigurationError, match="slope_feedforward"):
        law.step(random_weights(rng, robot.nv), q - ref.q, v - ref.v, np.ones(robot.nv))
    with pytest.raises(ConfigurationError, match="gradient_path"):
        GradientAdaptation(np.ones(5), 0.0, 0.0, box, gradient_path="both")


def test_update_signs_follow_the_paper(robot):
    """Eq. (35)-(38) with S > 0: e > 0 and s > 0 raise k1, k2, k3 and lambda1."""
    controller = adaptive(robot)
    q = np.array([0.3, 0.5, 0.8])
    ref = ReferenceSample(q - 0.01, np.zeros(3), np.zeros(3))
    v = np.full(3, 0.05)  # e' > 0 as well, so s > 0
    before = controller.weights.copy()
    controller.update(0.0, q, v, ref, controller.torque(0.0, q, v, ref))
    change = controller.weights.values - before.values
    assert np.all(change[[0, 2, 3, 4]] > 0), change
    assert np.all(change[1] > 0), "e e' > 0 raises lambda2 (eq. 39)"


def test_gradient_has_no_overflow_for_large_s(robot):
    """The printed 4 e^-2s / (1 + e^-2s)^2 overflows for s << 0; 1 - tanh^2 does not."""
    law = adaptive(robot).adaptation
    w = NNSMCWeights.from_gains(np.full(3, 10.0), np.ones(3), np.full(3, 12.5), np.ones(3), np.ones(3))
    e = np.array([-500.0, 500.0, -1e-3])
    edot = np.array([-1e3, 1e3, 0.0])
    with np.errstate(all="raise"):
        grad = law.gradient(w, e, edot, np.full(3, 1e-6))
    assert np.all(np.isfinite(grad))
    # Saturated tanh: du/ds = -k1 exactly; the products differ in order only (a few ulps).
    np.testing.assert_allclose(
        grad[0, :2], e[:2] * 1e-6 * (-12.5) * e[:2], rtol=1e-12, err_msg="dE/dlambda1, |s| >> 1"
    )


@pytest.mark.parametrize("seed", range(3))
def test_weights_stay_in_box_under_adversarial_inputs(robot, seed):
    rng = np.random.default_rng(seed)
    controller = NeuralSlidingModeController(
        robot,
        DT,
        sensitivity=ConstantSensitivity(rng.uniform(0, 1e3, 3)),
        learning_rates=np.full(5, 1e6),
    )
    box = controller.adaptation.box
    for k in range(500):
        scale = 10.0 ** rng.uniform(-6, 4)
        q = rng.uniform(-np.pi, np.pi, 3)
        v = scale * rng.normal(size=3)
        ref = ReferenceSample(q - scale * rng.normal(size=3), scale * rng.normal(size=3), np.zeros(3))
        controller.update(k * DT, q, v, ref, controller.torque(k * DT, q, v, ref))
        w = controller.weights
        assert box.contains(w), f"step {k}: {w.values} outside [{box.lower}, {box.upper}]"
        assert np.all(np.isfinite(controller.torque(k * DT, q, v, ref)))
        lam = w.lambda_eqv
        assert np.all(lam >= box.lower[0] / box.upper[1]) and np.all(lam <= box.upper[0] / box.lower[1])
    # Adversarial inputs must actually have pushed weights onto the bounds, or the test is vacuous.
    w = controller.weights.values
    assert np.any(w == box.upper) or np.any(w == box.lower)


def test_default_box_around_table2(robot):
    box = NeuralSlidingModeController(robot, DT).adaptation.box
    np.testing.assert_allclose(box.lower[0], [5.0, 5.0, 10.0], err_msg="lambda1 >= w0 / 2")
    np.testing.assert_allclose(box.upper[0], [50.0, 50.0, 100.0], err_msg="lambda1 <= 5 w0")
    np.testing.assert_allclose(box.lower[1], 0.5, err_msg="lambda2 >= w0 / 2")
    np.testing.assert_allclose(box.upper[1], 2.0, err_msg="lambda2 <= 2 w0")
    np.testing.assert_allclose(box.lower[2:], 0.0, err_msg="k >= 0")
    np.testing.assert_allclose(box.upper[2], [62.5, 75.0, 62.5], err_msg="k1 <= 5 w0")
    np.testing.assert_allclose(
        box.upper[3:], [[12.5, 15.0, 12.5]] * 2, err_msg="k2, k3 <= k1_0 * 1 rad/s"
    )


def test_dead_zones(robot):
    """Per joint: |e| below one count adapts nothing; between one and two counts only the gains."""
    controller = adaptive(robot, gain_dead_zone=GAIN_DEAD_ZONE, slope_dead_zone=SLOPE_DEAD_ZONE)
    q = np.array([0.3, 0.5, 0.8])
    e = np.array([0.9, 1.5, 3.0]) * ENCODER_COUNT  # inside both, between, outside both
    ref = ReferenceSample(q - e, np.zeros(3), np.zeros(3))
    v = np.full(3, 0.1)
    before = controller.weights.copy()
    controller.update(0.0, q, v, ref, controller.torque(0.0, q, v, ref))
    change = controller.weights.values - before.values
    np.testing.assert_array_equal(change[:, 0], 0.0, err_msg="joint 1 is inside both dead zones")
    np.testing.assert_array_equal(change[0:2, 1], 0.0, err_msg="joint 2: slopes must not adapt")
    assert np.all(change[2:, 1] != 0.0), "joint 2: gains must adapt"
    assert np.all(change[:, 2] != 0.0), "joint 3 adapts everything"


def test_inside_dead_zone_nothing_changes_over_many_steps(robot, rng):
    controller = NeuralSlidingModeController(robot, DT)
    initial = controller.weights.copy()
    for k in range(200):
        q = rng.uniform(-1, 1, 3)
        ref = ReferenceSample(
            q - 0.99 * ENCODER_COUNT * rng.uniform(-1, 1, 3), rng.normal(size=3), np.zeros(3)
        )
        v = rng.normal(size=3)
        controller.update(k * DT, q, v, ref, controller.torque(k * DT, q, v, ref))
    np.testing.assert_array_equal(
        controller.weights.values,
        initial.values,
        err_msg="weights must not move while every error is below one encoder count (dead zones)",
    )


def test_reset_restores_initial_weights_and_adapted_gains_are_copies(robot, rng):
    controller = NeuralSlidingModeController(
        robot, DT, sensitivity=FiniteDifferenceSensitivity(3, initial=1e-4)
    )
    initial = controller.adapted_gains()
    assert list(initial) == [*WEIGHT_NAMES, "lambda_eqv"]
    for key, value in initial.items():
        assert value.shape == (3,), key
    np.testing.assert_allclose(initial["lambda1"], [10, 10, 20], err_msg="Table 2 lambda")
    np.testing.assert_allclose(initial["k3"], 0.001, err_msg="Table 2 Ko")
    for k in range(50):
        q, v, ref = state(rng, 3, error_scale=0.2)
        controller.update(k * DT, q, v, ref, controller.torque(k * DT, q, v, ref))
    moved = controller.adapted_gains()
    assert any(not np.array_equal(moved[key], initial[key]) for key in WEIGHT_NAMES)
    moved["k1"][:] = -1.0
    assert np.all(controller.weights.k1 >= 0.0), "adapted_gains() must return copies"
    controller.reset()
    for key, value in controller.adapted_gains().items():
        np.testing.assert_array_equal(value, initial[key], err_msg=f"{key} after reset()")
    np.testing.assert_array_equal(
        controller.sensitivity.sensitivity(np.zeros(3)),
        1e-4,
        err_msg="reset() must restore the sensitivity estimate to its initial 1e-4 rad/(N m)",
    )


def test_default_learning_rates_scale_with_dt():
    np.testing.assert_allclose(
        default_learning_rates(1e-3, 2),
        np.repeat(np.array(ADAPTATION_RATES)[:, None], 2, 1) * 1e3,
        err_msg="eta = rho / dt, one column per joint",
    )
    np.testing.assert_allclose(
        default_learning_rates(5e-4, 3),
        2.0 * default_learning_rates(1e-3, 3),
        err_msg="halving dt doubles eta",
    )


def test_adaptation_speed_per_second_independent_of_dt(robot):
    """With the model sensitivity (~dt^2) and eta ~ 1/dt, one second of updates moves k1 the same."""
    q = np.array([0.3, 0.5, 0.8])
    ref = ReferenceSample(q - 0.01, np.zeros(3), np.zeros(3))
    v = np.zeros(3)
    moved = []
    for dt in (1e-3, 5e-4):
        controller = NeuralSlidingModeController(robot, dt)
        for _ in range(int(round(0.01 / dt))):
            controller.update(0.0, q, v, ref, np.zeros(3))
        moved.append(controller.weights.k1 - controller.initial_weights.k1)
    # Euler steps of dt and dt/2 of the same weight ODE differ by O(dt) of the change (measured:
    # 1.5e-4 relative); rtol = 1e-2 asks for the 1/dt scaling, without which they differ by 2x.
    np.testing.assert_allclose(moved[0], moved[1], rtol=1e-2, err_msg="k1 change over 10 ms")
    assert np.all(moved[0] > 0)


def test_default_sensitivity_is_the_model(robot):
    controller = NeuralSlidingModeController(robot, DT)
    assert isinstance(controller.sensitivity, ModelSensitivity)
    assert "ModelSensitivity" in repr(controller)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"learning_rates": -np.ones(5)}, "learning_rates"),
        ({"learning_rates": np.ones(4)}, "learning_rates"),
        ({"learning_rates": [1, 1, 1, 1, float("nan")]}, "learning_rates"),
        ({"gain_dead_zone": -1.0}, "gain_dead_zone"),
        ({"slope_dead_zone": float("nan")}, "slope_dead_zone"),
        ({"offset_input": float("inf")}, "offset_input"),
        ({"learning_rates": "fast"}, "learning_rates"),
        ({"gain_dead_zone": "x"}, "gain_dead_zone"),
        ({"gain_dead_zone": True}, "gain_dead_zone"),
        ({"gain_dead_zone": float("nan")}, "gain_dead_zone"),
        ({"slope_dead_zone": "1e-6"}, "slope_dead_zone"),
        ({"slope_dead_zone": False}, "slope_dead_zone"),
        ({"offset_input": "1"}, "offset_input"),
        ({"offset_input": True}, "offset_input"),
        ({"offset_input": float("nan")}, "offset_input"),
        ({"k1": 1000.0, "box": WeightBox.around(NNSMCWeights(np.ones((5, 3))))}, "outside the box"),
    ],
)
def test_bad_adaptation_parameters(robot, kwargs, match):
    with pytest.raises(ConfigurationError, match=match):
        NeuralSlidingModeController(robot, DT, **kwargs)


def test_bad_boxes():
    ok = np.ones((5, 3))
    with pytest.raises(ConfigurationError, match="Section 3.3"):
        WeightBox(np.zeros((5, 3)), ok)
    with pytest.raises(ConfigurationError, match="lower <= upper"):
        WeightBox(2.0 * ok, ok)
    with pytest.raises(ConfigurationError, match="shape"):
        WeightBox(np.ones((4, 3)), np.ones((4, 3)))
    lower = ok.copy()
    lower[3] = -1.0
    with pytest.raises(ConfigurationError, match=">= 0"):
        WeightBox(lower, ok)


def test_step_is_the_documented_closed_form(robot, rng):
    """``step`` = project(w - rates * active(e) * gradient(w, ...)), inputs unchanged.

    ``gradient`` is the one checked by central differences above; the hot path computes the same
    products in another order, so they agree to rounding: a few ulps of the step, far below
    rtol = 1e-12 of the weights, and far below any wrong factor (steps are > 1e-4 of the weights).
    """
    n = robot.nv
    law = adaptive(
        robot,
        rates=rng.uniform(0.5, 2.0, (5, n)),
        gain_dead_zone=GAIN_DEAD_ZONE,
        slope_dead_zone=SLOPE_DEAD_ZONE,
        box=None,  # the default box around Table 2, which some steps reach
    ).adaptation
    assert isinstance(law, GradientAdaptation)
    box = law.box
    # Joint 1 inside both dead zones, joint 2 between them, joint 3 outside both.
    e = np.array([0.9, 1.5, 3.0]) * ENCODER_COUNT * np.sign(rng.normal(size=n))
    clipped = free = 0
    for _ in range(20):
        w = NNSMCWeights(rng.uniform(box.lower, box.upper))
        before = w.copy()
        edot = rng.normal(size=n)
        sensitivity = rng.uniform(1e-2, 1e2, n)
        new = law.step(w, e, edot, sensitivity)
        np.testing.assert_array_equal(w.values, before.values, err_msg="step must not modify w")
        gate = np.zeros((5, n), dtype=bool)
        gate[0:2] = 0.5 * e**2 > SLOPE_DEAD_ZONE
        gate[2:] = 0.5 * e**2 > GAIN_DEAD_ZONE
        unclipped = w.values - law.learning_rates * gate * law.gradient(w, e, edot, sensitivity)
        expected = np.clip(unclipped, box.lower, box.upper)
        np.testing.assert_allclose(
            new.values, expected, rtol=1e-12, atol=0, err_msg="step vs its closed form"
        )
        outside = (unclipped < box.lower) | (unclipped > box.upper)
        clipped += np.count_nonzero(outside)
        free += np.count_nonzero(gate & ~outside)
    assert clipped > 0 and free > 0, "both the projection and free steps must be exercised"


def test_adaptation_law_is_composed_not_built_twice(robot, rng):
    """A given law is used as is; its own parameters may not also be passed to the controller.

    K_o is the network's (eq. 21), so the controller's even with a given law, which steps with it.
    """
    n = robot.nv
    box = WeightBox.around(NeuralSlidingModeController(robot, DT).initial_weights)
    law = GradientAdaptation(np.full(5, 2.0), 0.0, 0.0, box)
    controller = NeuralSlidingModeController(robot, DT, adaptation=law, offset_input=1.7)
    assert controller.adaptation is law
    assert controller.offset_input == 1.7
    q, v, ref = state(rng, n)
    np.testing.assert_allclose(
        controller.torque(0.0, q, v, ref),
        expected_torque(robot, controller.weights, q, v, ref, offset_input=1.7),
        rtol=1e-10,  # as in test_torque_is_model_part_plus_network_output
        atol=1e-10,
        err_msg="torque with the controller's K_o",
    )
    expected = law.step(
        controller.weights,
        q - ref.q,
        v - ref.v,
        controller.sensitivity.sensitivity(q),
        offset_input=1.7,
    )
    controller.update(0.0, q, v, ref, controller.torque(0.0, q, v, ref))
    np.testing.assert_array_equal(controller.weights.values, expected.values, err_msg="law's step")
    for name, value in (
        ("learning_rates", np.ones(5)),
        ("gain_dead_zone", 0.0),
        ("slope_dead_zone", 0.0),
        ("box", box),
    ):
        with pytest.raises(ConfigurationError, match=name):
            NeuralSlidingModeController(robot, DT, adaptation=law, **{name: value})
    with pytest.raises(ConfigurationError, match="AdaptationLaw"):
        NeuralSlidingModeController(robot, DT, adaptation=object())
    small = WeightBox(np.full((5, n), 0.5), np.ones((5, n)))
    with pytest.raises(ConfigurationError, match="outside the box"):
        NeuralSlidingModeController(
            robot, DT, adaptation=GradientAdaptation(np.ones(5), 0.0, 0.0, small)
        )
