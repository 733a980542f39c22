"""Super-twisting SMC: its law against eq. (14), continuity in s, the integral z, validation."""

from __future__ import annotations

import re

import numpy as np
import pytest

from nnsmc_pin import ConfigurationError, ReferenceSample, load_scenario
from nnsmc_pin.controllers import ComputedTorque, SlidingModeController, make_controller
from nnsmc_pin.controllers.super_twisting import (
    DEFAULT_K1,
    DEFAULT_K2,
    PERTURBATION_RATE_BOUND,
    SuperTwistingController,
)
from nnsmc_pin.simulation.simulator import simulate

DT = 1e-3


def random_state(rng, n=3):
    q = rng.uniform(-1.0, 1.0, n)
    v = rng.normal(size=n)
    ref = ReferenceSample(q + 0.05 * rng.normal(size=n), rng.normal(size=n), rng.normal(size=n))
    return q, v, ref


def test_zero_error_and_velocity_gives_gravity(robot, rng):
    controller = SuperTwistingController(robot, DT, k1=7.0, k2=30.0)
    gravity = ComputedTorque(robot).gravity
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, robot.nv)
        ref = ReferenceSample(q.copy(), np.zeros(robot.nv), np.zeros(robot.nv))
        tau = controller.torque(0.0, q, np.zeros(robot.nv), ref)
        # s = 0 exactly: every robust term vanishes, the two RNEA calls leave G(q) to rounding.
        np.testing.assert_allclose(tau, gravity(q), rtol=0.0, atol=1e-12, err_msg=f"q = {q}")


def test_the_law_is_eq14_with_the_super_twisting_term_for_alpha_tanh(robot, rng):
    """tau = tau_SMC(alpha = 0) - k1 |s|^(1/2) sign(s) + z: same surface, q_s'', model and K s."""
    k1, k2, z = np.array([3.0, 5.0, 0.5]), np.array([10.0, 20.0, 5.0]), np.array([0.4, -1.2, 0.3])
    controller = SuperTwistingController(robot, DT, k1=k1, k2=k2, integral_term=z)
    smc = SlidingModeController(robot, DT, switching_gain=0.0)
    for _ in range(10):
        q, v, ref = random_state(rng)
        s = controller.sliding_surface(q, v, ref)
        expected = smc.torque(0.0, q, v, ref) - k1 * np.sqrt(np.abs(s)) * np.sign(s) + z
        np.testing.assert_allclose(
            controller.torque(0.0, q, v, ref), expected, rtol=1e-12, atol=1e-12, err_msg=f"s = {s}"
        )
    np.testing.assert_array_equal(controller.robust_gain, smc.robust_gain, err_msg="Table 2's K")
    np.testing.assert_array_equal(controller.slope, smc.slope, err_msg="Table 2's lambda")


def test_the_switching_term_has_the_derivative_of_k1_sqrt_s_by_finite_differences(robot, rng):
    """d(tau - tau_SMC(alpha=0))/dv = -k1 / (2 |s|^(1/2)) on the diagonal, 0 off it."""
    k1 = np.array([3.0, 5.0, 0.5])
    controller = SuperTwistingController(robot, DT, k1=k1)
    smc = SlidingModeController(robot, DT, switching_gain=0.0)

    def switching(q, v, ref):
        return controller.torque(0.0, q, v, ref) - smc.torque(0.0, q, v, ref)

    for _ in range(5):
        q, v, ref = random_state(rng)
        s = controller.sliding_surface(q, v, ref)
        if np.min(np.abs(s)) < 0.05:  # keep the central difference away from the cusp at 0
            continue
        h = 1e-7
        jacobian = np.column_stack(
            [
                (switching(q, v + h * unit, ref) - switching(q, v - h * unit, ref)) / (2.0 * h)
                for unit in np.eye(3)
            ]
        )
        # ds/dv = I; the second derivative bounds the difference error at about k1 h^2 |s|^(-5/2).
        np.testing.assert_allclose(
            jacobian, np.diag(-k1 / (2.0 * np.sqrt(np.abs(s)))), rtol=1e-5, atol=1e-6, err_msg=f"s={s}"
        )


def test_the_torque_is_continuous_in_s(robot):
    """No jump at s = 0: |tau(+eps) - tau(-eps)| shrinks as 2 k1 eps^(1/2), unlike alpha sign(s)."""
    k1 = np.array([3.0, 5.0, 0.5])
    controller = SuperTwistingController(robot, DT, k1=k1)
    q = np.array([0.2, 0.6, 0.9])
    ref = ReferenceSample(q.copy(), np.array([0.3, -0.2, 0.1]), np.array([0.5, 0.1, -0.4]))
    at_zero = controller.torque(0.0, q, ref.v, ref)  # e = e' = 0: s = 0
    for eps in (1e-8, 1e-10, 1e-12):
        above = controller.torque(0.0, q, ref.v + eps, ref)  # s = e' = eps on every joint
        below = controller.torque(0.0, q, ref.v - eps, ref)
        sqrt_eps = np.sqrt(eps)
        # The model and K s terms move by c eps (c of tens of N m s/rad here), the super-twisting
        # term by k1 eps^(1/2) each side: at eps <= 1e-8 the first is below 1 % of the second.
        np.testing.assert_allclose(
            (below - above) / (2.0 * k1 * sqrt_eps), 1.0, rtol=1e-2, err_msg=f"eps = {eps}"
        )
        assert np.all(np.abs(above - at_zero) <= k1 * sqrt_eps + 100.0 * eps), (eps, above - at_zero)
    assert np.max(np.abs(above - below)) < 1e-4, "a jump at s = 0"


def test_torque_leaves_the_state_alone_and_z_enters_with_unit_gain(robot, rng):
    controller = SuperTwistingController(robot, DT)
    q, v, ref = random_state(rng)
    first = controller.torque(0.0, q, v, ref)
    np.testing.assert_array_equal(controller.torque(0.0, q, v, ref), first, err_msg="torque is pure")
    np.testing.assert_array_equal(controller.integral_term, 0.0, err_msg="torque changed z")
    shift = np.array([1.0, -2.0, 0.5])
    controller.integral_term = shift.copy()
    np.testing.assert_allclose(
        controller.torque(0.0, q, v, ref) - first, shift, rtol=1e-12, err_msg="dtau/dz = I"
    )


def test_update_integrates_minus_k2_sign_s(robot):
    k2 = np.array([10.0, 20.0, 40.0])
    initial = np.array([0.5, -0.25, 0.0])
    controller = SuperTwistingController(robot, DT, k2=k2, integral_term=initial)
    q = np.array([0.1, 0.5, 0.8])
    # e' = 0 and e = (+0.01, -0.01, 0): s = lambda e has the signs (+, -, 0).
    ref = ReferenceSample(q - np.array([0.01, -0.01, 0.0]), np.zeros(3), np.zeros(3))
    steps = 250
    logged = []
    for k in range(steps):
        tau = controller.torque(k * DT, q, np.zeros(3), ref)
        controller.update(k * DT, q, np.zeros(3), ref, tau)
        logged.append(controller.adapted_gains()["z"])
    expected = initial - steps * DT * k2 * np.array([1.0, -1.0, 0.0])
    np.testing.assert_allclose(controller.integral_term, expected, rtol=1e-12, err_msg="z after 250")
    np.testing.assert_allclose(
        np.diff(np.array(logged), axis=0),
        np.tile(-DT * k2 * [1.0, -1.0, 0.0], (steps - 1, 1)),
        rtol=1e-9,
        atol=1e-15,
        err_msg="one step of dt k2 per update",
    )
    assert controller.integral_term[2] == 0.0, "s = 0 leaves z alone (sign(0) = 0)"
    controller.reset()
    np.testing.assert_array_equal(controller.integral_term, initial, err_msg="reset")
    np.testing.assert_array_equal(controller.adapted_gains()["z"], initial, err_msg="adapted_gains")


def test_adapted_gains_are_a_copy(robot):
    controller = SuperTwistingController(robot, DT)
    controller.adapted_gains()["z"][:] = 5.0
    np.testing.assert_array_equal(controller.integral_term, 0.0, err_msg="z leaked")


def test_defaults_and_the_assumed_perturbation_rate(robot):
    controller = make_controller("super_twisting", robot, DT)
    np.testing.assert_array_equal(controller.k1, DEFAULT_K1, err_msg="k1")
    np.testing.assert_array_equal(controller.k2, DEFAULT_K2, err_msg="k2")
    assert DEFAULT_K2 > PERTURBATION_RATE_BOUND, "k2 > L, the first sufficient condition"
    assert "k1=" in repr(controller) and "integral_term=" in repr(controller)


@pytest.mark.parametrize(
    "gains, name, shown",
    [
        ({"k1": -1.0}, "k1", "-1"),
        ({"k1": 0.0}, "k1", "0"),
        ({"k1": [1.0, np.nan, 1.0]}, "k1", "nan"),
        ({"k2": 0.0}, "k2", "0"),
        ({"k2": [1.0, 2.0]}, "k2", r"\(2,\)"),
        ({"k2": np.inf}, "k2", "inf"),
        ({"slope": 0.0}, "slope", "0"),
        ({"robust_gain": -12.5}, "robust_gain", "-12.5"),
        ({"integral_term": [0.0, np.nan, 0.0]}, "integral_term", "nan"),
        ({"integral_term": [1.0, 2.0]}, "integral_term", r"\(2,\)"),
        ({"integral_term": "zero"}, "integral_term", "zero"),
        ({"integral_term": True}, "integral_term", "True"),
    ],
)
def test_bad_gains_are_refused_naming_the_value(robot, gains, name, shown):
    with pytest.raises(ConfigurationError, match=name) as caught:
        make_controller("super_twisting", robot, DT, **gains)
    assert re.search(shown, str(caught.value)), str(caught.value)


def test_plain_levant_law_and_negative_initial_z_are_accepted(robot):
    controller = make_controller(
        "super_twisting", robot, DT, robust_gain=0.0, integral_term=[-1.0, 0.0, 2.0]
    )
    np.testing.assert_array_equal(controller.robust_gain, 0.0, err_msg="K = 0")
    np.testing.assert_array_equal(controller.integral_term, [-1.0, 0.0, 2.0], err_msg="z0")


def test_z_is_logged_and_absorbs_the_payload_on_paper_exp():
    """After paper-exp's 2 kg step at 10 s, z moves toward the payload's gravity torque."""
    scenario = load_scenario("paper-exp")
    robot = scenario.nominal_robot()
    controller = make_controller("super_twisting", robot, scenario.dt)
    result = simulate(scenario, controller, duration=14.0)
    z = result.gains["z"]
    assert z.shape == (result.t.size, 3)
    np.testing.assert_array_equal(z[0], 0.0, err_msg="the log starts at the initial z")
    # The last row is logged before the last update: the controller is one step of dt k2 on.
    np.testing.assert_allclose(
        controller.integral_term,
        z[-1],
        rtol=0.0,
        atol=1.0001 * DEFAULT_K2 * scenario.dt,
        err_msg="the controller keeps z",
    )
    before = z[(result.t > 8.0) & (result.t <= 10.0)].mean(axis=0)
    after = z[result.t > 13.0].mean(axis=0)
    # Joint 2 carries the payload's gravity, m g l cos(.) of several N m at these poses.
    assert abs(after[1] - before[1]) > 2.0, (before, after)
