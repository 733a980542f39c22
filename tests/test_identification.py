"""The identification core: regressor, base parameters, estimators, consistency (issue 27 §1)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from nnsmc_pin.exceptions import IdentificationError
from nnsmc_pin.identification import (
    BaseParameters,
    FrictionParameters,
    IdentifiabilityReport,
    InertialParameters,
    consistency,
    least_squares,
    log_cholesky,
    pseudo_inertia_lmi,
    regressor,
    weighted_least_squares,
)
from nnsmc_pin.identification.estimators import log_cholesky_of
from nnsmc_pin.identification.regressor import friction_columns
from nnsmc_pin.model.inertial_parameters import pseudo_inertia

FRICTION = FrictionParameters(np.array([0.002, 0.5, 0.3]), np.array([0.002, 1.0, 0.5]))


def states(robot, count, rng):
    lower = np.maximum(robot.model.lowerPositionLimit, -np.pi)
    upper = np.minimum(robot.model.upperPositionLimit, np.pi)
    q = rng.uniform(lower, upper, (count, robot.nv))
    return q, rng.normal(size=(count, robot.nv)), rng.normal(size=(count, robot.nv))


def measured(robot, q, v, a, friction=FRICTION, smoothing=0.01):
    """rnea plus the friction model, sample by sample: the torques W pi must reproduce."""
    tau = np.array([robot.inverse_dynamics(*x) for x in zip(q, v, a, strict=True)])
    return tau + friction.viscous * v + friction.coulomb * np.tanh(v / smoothing)


@pytest.fixture(scope="module")
def base(robot):
    return BaseParameters.of_robot(robot, friction=True)


@pytest.fixture(scope="module")
def truth(robot):
    return InertialParameters.from_robot(robot, FRICTION)


def test_regressor_times_parameters_is_rnea_plus_friction(robot, truth, rng):
    q, v, a = states(robot, 50, rng)
    w = regressor(robot, q, v, a)
    assert w.shape == (50 * robot.nv, 12 * robot.nv)
    np.testing.assert_allclose(
        (w @ truth.vector()).reshape(50, robot.nv),
        measured(robot, q, v, a),
        rtol=0,
        atol=1e-12,
        err_msg="W pi must equal rnea(q, v, a) + f_v v + f_c tanh(v / v_s), row k nv + j = joint j",
    )
    no_friction = regressor(robot, q, v, a, friction=False)
    np.testing.assert_allclose(
        no_friction, w[:, : 10 * robot.nv], rtol=0, atol=0, err_msg="friction columns come last"
    )


def test_friction_columns_are_per_joint():
    columns = friction_columns(np.array([[0.5, -2.0]]), 0.01)
    expected = np.array([[0.5, np.tanh(50.0), 0, 0], [0, 0, -2.0, np.tanh(-200.0)]])
    np.testing.assert_allclose(columns, expected, rtol=0, atol=1e-15, err_msg="[v_j, tanh(v_j/v_s)]")


def test_regressor_refuses_a_bad_sample(robot):
    with pytest.raises(Exception, match="sample 1"):
        regressor(robot, [[0, 0, 0], [0, np.nan, 0]], np.zeros((2, 3)), np.zeros((2, 3)))


def test_base_parameters_reproduce_the_torques_and_map_back(robot, base, truth, rng):
    assert base.rank == 21, base.names  # 15 inertial combinations and 6 friction coefficients
    q, v, a = states(robot, 40, rng)
    w = regressor(robot, q, v, a)
    beta = base.of(truth)
    np.testing.assert_allclose(
        base.reduce(w) @ beta, w @ truth.vector(), rtol=0, atol=1e-11, err_msg="W1 beta = W pi"
    )
    # Back: any full vector with K pi = beta gives the same torques; the least change of a prior
    # keeps the prior's unobservable part.
    prior = truth.vector() * 1.3
    full = base.full(beta, prior)
    np.testing.assert_allclose(base.of(full), beta, rtol=0, atol=1e-12, err_msg="K full(beta) = beta")
    np.testing.assert_allclose(w @ full, w @ truth.vector(), rtol=0, atol=1e-10, err_msg="same torques")
    projector = base.null_space_projector()
    np.testing.assert_allclose(
        projector @ full, projector @ prior, rtol=0, atol=1e-12, err_msg="null part is the prior's"
    )
    # The names say which full parameters combine: joint 3's mass enters joint 2's first moment.
    assert "joint2.mcz + 0.5 joint3.m" in base.names
    assert all(
        base.is_friction(i) for i, n in enumerate(base.names) if n.endswith(("viscous", "coulomb"))
    )


def test_noiseless_data_identify_the_base_parameters(robot, base, truth, rng):
    q, v, a = states(robot, 300, rng)
    estimate = least_squares(regressor(robot, q, v, a), measured(robot, q, v, a), base=base)
    expected = base.of(truth)
    error = np.abs(estimate.beta - expected) / np.maximum(np.abs(expected), 1.0)
    assert error.max() < 1e-8, dict(zip(base.names, error, strict=True))


def test_a_rank_deficient_regressor_is_refused(robot, base):
    q = np.zeros((200, 3))  # at rest in one pose: nothing but gravity is excited
    w = regressor(robot, q, np.zeros((200, 3)), np.zeros((200, 3)))
    with pytest.raises(IdentificationError, match="rank .* richer excitation"):
        least_squares(w, np.zeros((200, 3)), base=base)
    with pytest.raises(IdentificationError, match="log at least"):
        least_squares(w[:6], np.zeros((2, 3)), base=base)


def test_consistency_catches_a_bad_inertia(truth):
    report = consistency(truth)
    assert report.consistent and not report.positive_definite  # point masses: on the boundary
    bodies = truth.bodies.copy()
    bodies[1, 0] = -1.0  # a negative mass
    assert not consistency(InertialParameters(bodies, truth.joint_names)).consistent
    bodies = truth.bodies.copy()
    bodies[2, 4] += 1.0  # I_xx grows alone: the triangle inequality I_yy + I_zz >= I_xx breaks
    report = consistency(InertialParameters(bodies, truth.joint_names))
    assert not report.consistent and report.bodies[2].triangle_margin < 0 and report.min_eigenvalue < 0
    inertia = pin.Inertia(2.0, np.array([0.1, 0.0, 0.2]), np.diag([0.02, 0.03, 0.04]))
    solid = InertialParameters(np.tile(inertia.toDynamicParameters(), (3, 1)), truth.joint_names)
    assert consistency(solid).positive_definite


def test_pseudo_inertia_and_log_cholesky_agree_with_pinocchio(rng):
    for _ in range(5):
        theta = rng.normal(size=10) * 0.5
        chol = pin.LogCholeskyParameters(theta)
        body = np.asarray(chol.toDynamicParameters())
        np.testing.assert_allclose(
            pseudo_inertia(body),
            pin.PseudoInertia.FromDynamicParameters(body).toMatrix(),
            rtol=0,
            atol=1e-12,
            err_msg="pseudo-inertia of the ten parameters",
        )
        np.testing.assert_allclose(
            log_cholesky_of(body), theta, rtol=0, atol=1e-10, err_msg="log_cholesky_of inverts pin's map"
        )


def test_log_cholesky_jacobian_by_finite_differences(rng):
    theta = rng.normal(size=10) * 0.3
    jacobian = np.asarray(pin.LogCholeskyParameters(theta).calculateJacobian())
    step = 1e-6
    numeric = np.column_stack(
        [
            (
                np.asarray(pin.LogCholeskyParameters(theta + step * e).toDynamicParameters())
                - np.asarray(pin.LogCholeskyParameters(theta - step * e).toDynamicParameters())
            )
            / (2 * step)
            for e in np.eye(10)
        ]
    )
    np.testing.assert_allclose(jacobian, numeric, rtol=1e-6, atol=1e-8, err_msg="d pi / d theta")


@pytest.fixture(scope="module")
def noisy(robot, truth):
    rng = np.random.default_rng(7)
    q, v, a = states(robot, 400, rng)
    w = regressor(robot, q, v, a)
    tau = measured(robot, q, v, a)
    tau = tau + rng.normal(size=tau.shape) * 0.02 * tau.std(axis=0)
    prior = InertialParameters(truth.bodies * 1.3, truth.joint_names, None)
    return w, tau, prior


def test_consistent_estimators_are_consistent_on_noisy_data(base, truth, noisy):
    w, tau, prior = noisy
    wls = weighted_least_squares(w, tau, base, prior)
    expected = base.of(truth)
    information = np.linalg.inv(wls.covariance)

    def distance(beta):
        return float(np.sqrt((beta - expected) @ information @ (beta - expected)))

    for estimate in (log_cholesky(w, tau, base, prior), pseudo_inertia_lmi(w, tau, base, prior)):
        assert estimate.consistent, estimate.consistency.lines()
        assert estimate.full is not None and estimate.consistency.min_eigenvalue > -1e-9
        # The truth is consistent, and the fit is the projection of least squares' estimate on
        # the consistent set in the metric of its covariance (up to the null-space penalty), so
        # it is no farther from the truth in that metric.
        assert distance(estimate.beta) <= 1.01 * distance(wls.beta), (
            estimate.method,
            distance(estimate.beta),
            distance(wls.beta),
        )
        np.testing.assert_allclose(
            estimate.residual_rms, wls.residual_rms, rtol=0.1, err_msg=f"{estimate.method} fits as well"
        )
    # Least squares' full parameters (least change of the prior) need not be consistent: the
    # estimate carries its report either way.
    assert wls.consistency is not None and len(wls.consistency.bodies) == 3


def test_the_identifiability_report_names_what_the_data_do_not_determine(base, noisy):
    w, tau, prior = noisy
    report = IdentifiabilityReport.of(weighted_least_squares(w, tau, base, prior))
    missing = {p.name for p in report.unidentified}
    assert "joint1.coulomb" in missing and "joint1.viscous" in missing  # 0.002 N m under 2 % noise
    assert "joint2.mcz + 0.5 joint3.m" not in missing
    text = "\n".join(report.lines())
    assert "not identified at this noise" in text and "joint1.coulomb" in text
    fields = report.as_dict()
    entry = next(p for p in fields["parameters"] if p["name"] == "joint1.coulomb")
    assert entry["estimate"] is None and not entry["identifiable"]


def test_lmi_without_clarabel_says_how_to_install(monkeypatch, base, noisy):
    import builtins

    real_import = builtins.__import__

    def no_clarabel(name, *args, **kwargs):
        if name == "clarabel":
            raise ImportError("no clarabel")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_clarabel)
    w, tau, prior = noisy
    with pytest.raises(Exception, match=r"pip install clarabel.*log_cholesky"):
        pseudo_inertia_lmi(w, tau, base, prior)


def test_an_excitation_outside_the_joint_limits_is_refused(robot):
    from nnsmc_pin.identification import ExcitationLimits, design_excitation

    limits = ExcitationLimits.of_robot(robot)
    wide = ExcitationLimits(limits.lower - 1.0, limits.upper, limits.velocity, limits.acceleration)
    with pytest.raises(Exception, match=r"joint1 \[.*\] rad leave the joint's"):
        design_excitation(robot, wide, harmonics=2, max_iterations=1)


def test_an_excitation_starts_and_ends_at_rest_with_analytic_derivatives(rng):
    from nnsmc_pin.identification import FourierExcitation

    excitation = FourierExcitation(4.0, rng.normal(size=(3, 3)), rng.normal(size=(3, 3)), np.zeros(3))
    q, v, a = excitation.table([0.0, 4.0, 8.0])
    np.testing.assert_allclose(v, 0.0, rtol=0, atol=1e-12, err_msg="at rest every period")
    np.testing.assert_allclose(a, 0.0, rtol=0, atol=1e-12, err_msg="at rest every period")
    t = np.linspace(0.3, 3.7, 9)
    step = 1e-5
    q_plus, v_plus, _ = excitation.table(t + step)
    q_minus, v_minus, _ = excitation.table(t - step)
    _, v_mid, a_mid = excitation.table(t)
    np.testing.assert_allclose(
        (q_plus - q_minus) / (2 * step), v_mid, rtol=0, atol=1e-8, err_msg="v = dq/dt"
    )
    np.testing.assert_allclose(
        (v_plus - v_minus) / (2 * step), a_mid, rtol=0, atol=1e-7, err_msg="a = dv/dt"
    )
