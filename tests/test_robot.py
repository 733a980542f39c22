"""Model layer: dynamics properties, payload, perturbation, singular set and conditioning."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import load_scenario
from nnsmc_pin.model.consistency import (
    condition_numbers,
    is_inertia_singular,
    model_checks,
)


def test_mass_matrix_symmetric_positive_definite(robot, rng):
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, 3)
        m = robot.mass_matrix(q)
        np.testing.assert_array_equal(m, m.T, err_msg=f"mass matrix must be exactly symmetric, q={q}")
        assert np.linalg.eigvalsh(m).min() > 0, f"M not positive definite at q={q}"


def test_rnea_is_m_a_plus_c_v_plus_g(robot, rng):
    for _ in range(50):
        q, v, a = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3), rng.normal(size=3)
        expected = robot.mass_matrix(q) @ a + robot.coriolis_matrix(q, v) @ v + robot.gravity(q)
        np.testing.assert_allclose(
            robot.inverse_dynamics(q, v, a),
            expected,
            atol=1e-12,
            err_msg=f"RNEA against M a + C v + G, q={q}",
        )
        np.testing.assert_allclose(
            robot.forward_dynamics(q, v, expected),
            a,
            atol=1e-8,
            err_msg="ABA must invert RNEA (M is well conditioned at random states)",
        )


def test_gravity_is_gradient_of_potential(robot, params, rng):
    """G = dV/dq with V = sum m g z, by central differences of the frame heights."""

    def potential(q):
        placements = robot.frame_placements(q)
        return params.gravity * (
            params.m2 * placements["link3"][2, 3] + params.m3 * placements["tool"][2, 3]
        )

    h = 1e-6
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 3)
        grad = [(potential(q + h * e) - potential(q - h * e)) / (2 * h) for e in np.eye(3)]
        np.testing.assert_allclose(
            robot.gravity(q),
            grad,
            atol=1e-7,
            err_msg=f"G(q) against the gradient of the potential energy, q={q}",
        )


def test_ee_jacobian_by_finite_differences(robot, rng):
    h = 1e-6
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 3)
        fd = np.column_stack(
            [(robot.ee_position(q + h * e) - robot.ee_position(q - h * e)) / (2 * h) for e in np.eye(3)]
        )
        np.testing.assert_allclose(
            robot.ee_jacobian(q)[:3],
            fd,
            atol=1e-8,
            err_msg=f"end-effector position Jacobian against central differences, q={q}",
        )


def test_payload_returns_new_model_and_adds_point_mass_inertia(robot, params, rng):
    before = robot.total_mass
    heavy = robot.with_payload(2.0)
    assert robot.total_mass == before, "the nominal model must stay untouched"
    assert heavy.total_mass == pytest.approx(before + 2.0)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 3)
        jac = robot.ee_jacobian(q)[:3]
        np.testing.assert_allclose(
            heavy.mass_matrix(q) - robot.mass_matrix(q),
            2.0 * jac.T @ jac,
            atol=1e-12,
            err_msg="a point mass adds m J^T J",
        )
        tool_z_jac = jac[2]
        np.testing.assert_allclose(
            heavy.gravity(q) - robot.gravity(q),
            2.0 * params.gravity * tool_z_jac,
            atol=1e-12,
            err_msg="a 2 kg tip payload adds m g J_z^T to G",
        )


def test_perturbation_scales_masses_and_lengths(robot):
    q = np.array([0.2, 0.7, 0.4])
    scaled = robot.perturbed(mass_scale=1.2, length_scale=1.1)
    np.testing.assert_allclose(
        scaled.total_mass, 1.2 * robot.total_mass, err_msg="total mass scaled by mass_scale 1.2"
    )
    np.testing.assert_allclose(
        scaled.ee_position(q),
        1.1 * robot.ee_position(q),
        atol=1e-14,
        err_msg="end-effector position scaled by length_scale 1.1",
    )
    # Point masses: M scales with mass * length^2, G with mass * length.
    np.testing.assert_allclose(
        scaled.mass_matrix(q),
        1.2 * 1.21 * robot.mass_matrix(q),
        atol=1e-12,
        err_msg="point-mass M scales with mass * length^2 = 1.2 * 1.1^2",
    )
    np.testing.assert_allclose(
        scaled.gravity(q),
        1.2 * 1.1 * robot.gravity(q),
        atol=1e-12,
        err_msg="point-mass G scales with mass * length = 1.2 * 1.1",
    )
    per_joint = robot.perturbed(mass_scale=[1.0, 1.0, 2.0])
    assert per_joint.model.inertias[3].mass == pytest.approx(2 * robot.model.inertias[3].mass)
    assert robot.total_mass == pytest.approx(15.0)


def test_singular_set_is_both_links_vertical(robot, rng):
    for q in ([0.3, 0.0, 0.0], [1.0, np.pi, 0.0], [-2.0, 0.0, np.pi]):
        q = np.array(q)
        assert is_inertia_singular(q)
        assert np.linalg.eigvalsh(robot.mass_matrix(q)).min() < 1e-12
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, 3)
        assert not is_inertia_singular(q)
        # det M = m11 * m3 l2^2 l3^2 (m2 + m3 s3^2): zero only where m11 is.
        m = robot.mass_matrix(q)
        np.testing.assert_allclose(
            np.linalg.det(m),
            m[0, 0] * 5 * 0.25 * 0.04 * (5 + 5 * np.sin(q[2]) ** 2),
            rtol=1e-9,
            err_msg=f"det M against m11 m3 l2^2 l3^2 (m2 + m3 s3^2), q={q}",
        )


def test_condition_number_along_paper_trajectory(robot):
    scenario = load_scenario("paper-sim")
    times = np.arange(0.0, 40.0, 0.01)
    cond = condition_numbers(robot, scenario.reference, times)
    # At t = 0, 10, 20, 30 s the arm is 3 deg from vertical: m11 ~ m3 (l3 sin 3 deg)^2 ~ 5.5e-4.
    worst = times[np.argmax(cond)]
    assert worst % 10.0 == pytest.approx(0.0, abs=0.011)
    assert 5e3 < cond.max() < 1e4
    assert np.median(cond) < 100


def test_model_checks_all_pass(robot, params):
    checks = model_checks(robot, params, count=100)
    assert all(check.passed for check in checks), [c for c in checks if not c.passed]
