"""The joint-3 hydraulic cylinder, eq. (3)-(6)."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import ActuatorRangeError, HydraulicCylinder, ManipulatorParams


@pytest.fixture
def cylinder():
    return HydraulicCylinder.from_params(ManipulatorParams())


def test_stroke_and_range(cylinder):
    assert np.degrees(cylinder.q3_max) == pytest.approx(97.05, abs=0.01)
    assert cylinder.stroke == pytest.approx(0.2471 + 0.036 - 0.2453)
    assert cylinder.position(0.0) == pytest.approx(cylinder.stroke)
    assert cylinder.position(cylinder.q3_max) == pytest.approx(0.0, abs=1e-15)


def test_jacobian_is_derivative_of_eq3(cylinder, rng):
    h = 1e-7
    for q3 in rng.uniform(h, cylinder.q3_max - h, 50):
        fd = (cylinder.position(q3 + h) - cylinder.position(q3 - h)) / (2 * h)
        np.testing.assert_allclose(
            cylinder.jacobian(q3),
            fd,
            rtol=1e-6,
            atol=1e-12,
            err_msg=f"eq. (4) Jacobian against a central difference of eq. (3), q3={q3}",
        )
        assert cylinder.jacobian(q3) < 0, "opening the elbow retracts the piston"


def test_printed_eq4_is_the_magnitude(cylinder, rng):
    d1, d2 = cylinder.d1, cylinder.d2
    for q3 in rng.uniform(0.01, cylinder.q3_max, 20):
        printed = (
            d1 * d2 * np.sin(np.pi - q3) / np.sqrt(d1**2 + d2**2 - 2 * d1 * d2 * np.cos(np.pi - q3))
        )
        np.testing.assert_allclose(
            printed,
            -cylinder.jacobian(q3),
            rtol=1e-14,
            err_msg=f"printed eq. (4) against -J_a3 (the printed one is its magnitude), q3={q3}",
        )


def test_inverse_map_round_trip(cylinder, rng):
    q3 = rng.uniform(0, cylinder.q3_max, 100)
    np.testing.assert_allclose(
        cylinder.joint_angle(cylinder.position(q3)),
        q3,
        atol=1e-9,
        err_msg="joint_angle(position(q3)) against q3 [rad]",
    )


def test_torque_is_virtual_work(cylinder):
    """tau3 dq3 = F3 dd3 (eq. 5): power is the same in joint and actuator space."""
    q3, force, v3 = 0.8, 1500.0, 0.3
    power_joint = cylinder.joint_torque(q3, force) * v3
    power_actuator = force * cylinder.actuator_velocity([0, 0, q3], [0, 0, v3])[2]
    assert power_joint == pytest.approx(power_actuator)
    assert cylinder.joint_torque(q3, force) < 0


def test_actuator_velocity_map(cylinder):
    q, v = np.array([0.1, 0.2, 0.5]), np.array([1.0, -2.0, 0.5])
    mapped = cylinder.actuator_velocity(q, v)
    np.testing.assert_allclose(
        mapped[:2],
        v[:2],
        err_msg="joints 1 and 2 are direct drives: actuator velocity equals joint velocity",
    )
    assert mapped[2] == pytest.approx(cylinder.jacobian(0.5) * 0.5)


@pytest.mark.parametrize("d3", [-1e-3, 0.05])
def test_piston_outside_stroke_raises(cylinder, d3):
    with pytest.raises(ActuatorRangeError, match="outside the stroke"):
        cylinder.joint_angle(d3)


@pytest.mark.parametrize("q3", [-0.1, 2.0])
def test_angle_outside_stroke_raises(cylinder, q3):
    with pytest.raises(ActuatorRangeError, match="radians"):
        cylinder.position(q3)
