"""Plant sensitivity dq_i/dtau_i: the model's one-step value, the safe finite-difference ratio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from nnsmc_pin import ConfigurationError
from nnsmc_pin.controllers import FiniteDifferenceSensitivity, ModelSensitivity
from nnsmc_pin.plant.runge_kutta import integrate
from nnsmc_pin.studies import compare_sensitivities

DT = 1e-3
TABLE2_FRICTION = (0.002, 0.02, 0.02)


def test_model_sensitivity_is_half_dt_squared_aba_derivative(robot, rng):
    """PINOCCHIO_FACTS: computeABADerivatives' ddq_dtau is M^-1; ours uses computeMinverse."""
    model, data = robot.model, robot.model.createData()
    sensitivity = ModelSensitivity(robot, DT)
    for _ in range(20):
        q, v, tau = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3), rng.normal(size=3)
        _, _, ddq_dtau = pin.computeABADerivatives(model, data, q, v, tau)
        np.testing.assert_allclose(
            ddq_dtau,
            np.linalg.inv(robot.mass_matrix(q)),
            rtol=1e-9,
            atol=1e-12,
            err_msg="ABA derivative dqdd/dtau must be M^-1",
        )
        np.testing.assert_allclose(
            sensitivity.sensitivity(q),
            0.5 * DT**2 * np.diag(ddq_dtau),
            rtol=1e-9,
            err_msg=f"model sensitivity against dt^2/2 diag(M^-1), q={q}",
        )


def test_model_sensitivity_matches_one_step_response(robot, rng):
    """Central difference of q after one held-torque period, integrated finely (RK4, 20 substeps).

    The response is dt^2/2 M^-1 plus O(dt^3) terms from the velocity-dependent dynamics and the
    change of M over the step: a relative 1e-2 is generous at dt = 1 ms away from the singular pose.
    """
    sensitivity = ModelSensitivity(robot, DT)

    def step(q, v, tau, substeps=20):
        # Classical RK4 (the simulator's rk4_step) with the torque held over the period.
        q, _ = integrate(
            lambda t, q, v: robot.forward_dynamics(q, v, tau), q, v, DT / substeps, substeps
        )
        return q

    for _ in range(5):
        q = np.array([rng.uniform(-1, 1), rng.uniform(0.3, 1.2), rng.uniform(0.3, 1.2)])
        v, tau = 0.3 * rng.normal(size=3), robot.gravity(q) + rng.normal(size=3)
        probe = 1e-2
        true = np.array(
            [
                (step(q, v, tau + probe * b) - step(q, v, tau - probe * b))[j] / (2 * probe)
                for j, b in enumerate(np.eye(3))
            ]
        )
        np.testing.assert_allclose(
            sensitivity.sensitivity(q),
            true,
            rtol=1e-2,
            err_msg=f"model sensitivity against a probed RK4 step, q={q}",
        )


def feed(estimator, qs, taus):
    values = []
    for q, tau in zip(qs, taus):
        values.append(estimator.sensitivity(q))
        estimator.observe(q, tau)
    values.append(estimator.sensitivity(qs[-1]))
    return np.array(values)


@pytest.mark.parametrize("sign_only", [False, True])
def test_finite_difference_safe_when_torque_constant(sign_only):
    estimator = FiniteDifferenceSensitivity(3, sign_only=sign_only, initial=5e-4)
    steps = 100
    qs = np.linspace(0, 1, steps)[:, None] * np.ones(3)  # moving, torque held: Delta tau = 0
    values = feed(estimator, qs, np.ones((steps, 3)))
    assert np.all(np.isfinite(values))
    assert np.all((values >= 0) & (values <= estimator.bound))
    # Delta tau = 0 carries no information: every raw sample is 0, the estimate decays to it.
    np.testing.assert_allclose(
        values[-1],
        5e-4 * (1 - estimator.smoothing) ** (steps - 2),
        rtol=1e-12,
        err_msg="with Delta tau = 0 the estimate decays geometrically from its initial 5e-4",
    )


def test_finite_difference_regularization_limits():
    estimator = FiniteDifferenceSensitivity(1, regularization=1e-3, bound=1.0)
    # |Delta tau| >> eps: the ratio itself.
    np.testing.assert_allclose(
        estimator.raw_ratio(np.array([2e-4]), np.array([1.0])),
        2e-4,
        rtol=1e-6,
        err_msg="regularized ratio against Delta q / Delta tau when |Delta tau| >> eps",
    )
    # Delta tau -> 0: goes to 0 like Delta q Delta tau / eps^2, never divides by zero.
    for dtau in (1e-6, 1e-12, 0.0, -0.0):
        value = estimator.raw_ratio(np.array([1e-4]), np.array([dtau]))
        assert np.isfinite(value[0]) and 0 <= value[0] <= 1e-4 * abs(dtau) / 1e-6 + 1e-300
    # Negative ratios (noise, motion) are clipped to 0, never reversing the gradient.
    assert estimator.raw_ratio(np.array([1e-4]), np.array([-1.0]))[0] == 0.0
    # Non-finite input is dropped.
    assert estimator.raw_ratio(np.array([np.inf]), np.array([1.0]))[0] == 0.0


def test_finite_difference_sign_flips_and_noise(rng):
    estimator = FiniteDifferenceSensitivity(3)
    steps = 2000
    # Alternating torque steps with noisy position response: sign of Delta q Delta tau flips.
    taus = np.cumsum(
        np.where(np.arange(steps) % 2 == 0, 1.0, -1.0)[:, None] * rng.uniform(0, 1e-2, (steps, 3)),
        axis=0,
    )
    qs = 1e-3 * rng.normal(size=(steps, 3)) + 1e-7 * taus
    values = feed(estimator, qs, taus)
    assert np.all(np.isfinite(values))
    assert np.all((values >= 0) & (values <= estimator.bound))
    assert np.any(values > 0), "noise with both signs must not pin the estimate at a bound"
    assert np.all(values < estimator.bound)


def test_finite_difference_recovers_a_clean_linear_plant(rng):
    """Delta q_k = S Delta tau_{k-1} exactly: the filtered estimate converges to S."""
    true = np.array([2e-4, 5e-5, 8e-4])
    estimator = FiniteDifferenceSensitivity(3, regularization=1e-6, smoothing=0.1)
    steps = 300
    taus = rng.normal(size=(steps, 3))
    qs = np.zeros((steps, 3))
    for k in range(2, steps):
        qs[k] = qs[k - 1] + true * (taus[k - 1] - taus[k - 2])
    feed(estimator, qs, taus)
    # Samples with Delta tau < 0 give the same positive ratio: every raw sample equals S
    # up to the regularization eps^2 / Delta tau^2 ~ 1e-12.
    np.testing.assert_allclose(
        estimator.sensitivity(qs[-1]),
        true,
        rtol=1e-6,
        err_msg="finite-difference estimate against the true sensitivity, negative Delta tau included",
    )


def test_finite_difference_reset():
    estimator = FiniteDifferenceSensitivity(2, initial=1e-4)
    feed(
        estimator,
        np.random.default_rng(0).normal(size=(20, 2)),
        np.random.default_rng(1).normal(size=(20, 2)),
    )
    estimator.reset()
    np.testing.assert_array_equal(
        estimator.sensitivity(np.zeros(2)),
        1e-4,
        err_msg="reset() must restore the initial estimate 1e-4 rad/(N m)",
    )


@pytest.mark.parametrize(
    "kwargs",
    [
        {"regularization": 0.0},
        {"regularization": float("nan")},
        {"bound": -1.0},
        {"smoothing": 0.0},
        {"smoothing": 1.5},
        {"initial": -1e-4},
        {"initial": 1.0},
        {"smoothing": True},
        {"smoothing": "0.1"},
        {"initial": "0"},
    ],
)
def test_finite_difference_bad_parameters(kwargs):
    with pytest.raises(ConfigurationError):
        FiniteDifferenceSensitivity(3, **kwargs)


def test_model_sensitivity_bad_dt(robot):
    for bad_dt in (0.0, "0.001", True, float("nan")):
        with pytest.raises(ConfigurationError, match="dt"):
            ModelSensitivity(robot, bad_dt)


def test_model_beats_finite_difference_on_plant_with_friction_noise_payload(robot):
    """The comparison that makes the model the default (see controllers/sensitivity.py).

    Plant: 2 kg payload at the tool, Table 2 friction, 1e-5 rad position noise. The model ignores
    the payload, so it overestimates S by the inertia ratio, tens of percent; it must still be
    within a factor 2 and have the right sign everywhere. The paper's ratio mostly measures
    v dt / Delta tau, which is orders of magnitude off.
    """
    comparison = compare_sensitivities(
        robot,
        plant=robot.with_payload(2.0),
        viscous_friction=TABLE2_FRICTION,
        coulomb_friction=TABLE2_FRICTION,
        noise_std=1e-5,
        duration=1.0,
    )
    scores = {score.name: score for score in comparison.scores}
    model, ratio = scores["model"], scores["finite-difference"]
    assert comparison.best == "model"
    np.testing.assert_array_equal(
        model.sign_agreement,
        1.0,
        err_msg="the model sensitivity's sign must agree with the true plant's on every joint",
    )
    assert np.all(model.median_relative_error < 1.0), model
    assert np.all(model.median_ratio > 1.0), "a payload makes the true plant heavier than the model"
    assert np.all(ratio.median_relative_error > 10.0), ratio
    text = comparison.table()
    assert "model" in text and "finite-difference" in text


def test_comparison_on_exact_plant_is_exact_for_the_model(robot):
    """No payload, friction or noise: the model's value is the true one-step sensitivity.

    RK4 with 2 substeps reproduces dt^2/2 M^-1 up to O(dt^3): 1e-3 relative.
    """
    comparison = compare_sensitivities(robot, duration=0.5)
    model = next(score for score in comparison.scores if score.name == "model")
    np.testing.assert_allclose(
        model.median_ratio,
        1.0,
        rtol=1e-3,
        err_msg="median model / true sensitivity ratio without payload, friction or noise",
    )


def test_comparison_bad_parameters(robot):
    with pytest.raises(ConfigurationError):
        compare_sensitivities(robot, duration=0.0)
    with pytest.raises(ConfigurationError):
        compare_sensitivities(robot, noise_std=-1.0)
    with pytest.raises(ConfigurationError, match="viscous_friction"):
        compare_sensitivities(robot, viscous_friction=[1.0, 2.0])
    with pytest.raises(ConfigurationError, match="dt"):
        compare_sensitivities(robot, dt="0.001")
    with pytest.raises(ConfigurationError, match="duration"):
        compare_sensitivities(robot, duration=True)
