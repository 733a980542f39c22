"""Reference trajectories: eq. (44)-(45) in closed form, derivatives by finite differences, tables."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import load_scenario
from nnsmc_pin.trajectory import ReferenceSample, reference_table

# Eq. (45) as the paper prints it [deg, s]: q1 = 30 sin(2 pi t/5), q2 = 20 + 20 sin(2 pi t/5 + pi/2),
# q3 = 40 + 20 sin(2 pi t/5); written out here, not read from the scenario file.
EQ45_OFFSET = np.array([0.0, 20.0, 40.0])
EQ45_AMPLITUDE = np.array([30.0, 20.0, 20.0])
EQ45_PHASE = np.array([0.0, np.pi / 2, 0.0])
EQ45_OMEGA = 2 * np.pi / 5.0


@pytest.mark.parametrize("name", ["paper-sim", "paper-exp"])
def test_velocity_and_acceleration_are_derivatives(name):
    reference = load_scenario(name).reference
    h = 1e-5
    times = np.linspace(0.0, 40.0, 17)
    q_minus, v_minus, _ = reference.table(times - h)
    q_plus, v_plus, _ = reference.table(times + h)
    _, v, a = reference.table(times)
    # Central differences: truncation h^2/6 |q'''| ~ 2e-11 (|q'''| = A omega^3 <= 1.1 rad/s^3 for
    # eq. 44-45) plus rounding eps |q| / h ~ 4e-11; 1e-8 leaves a margin and still catches a wrong
    # factor in a derivative (an error of order A omega ~ 0.1-0.7 rad/s).
    np.testing.assert_allclose(
        v, (q_plus - q_minus) / (2 * h), atol=1e-8, err_msg=f"{name}: q_d' against dq_d/dt"
    )
    np.testing.assert_allclose(
        a, (v_plus - v_minus) / (2 * h), atol=1e-8, err_msg=f"{name}: q_d'' against dq_d'/dt"
    )


def test_paper_exp_reference_is_eq_45_in_closed_form():
    reference = load_scenario("paper-exp").reference
    times = np.linspace(0.0, 12.0, 49)
    angle = EQ45_OMEGA * times[:, None] + EQ45_PHASE
    expected = (
        np.deg2rad(EQ45_OFFSET + EQ45_AMPLITUDE * np.sin(angle)),
        np.deg2rad(EQ45_AMPLITUDE * EQ45_OMEGA * np.cos(angle)),
        np.deg2rad(-EQ45_AMPLITUDE * EQ45_OMEGA**2 * np.sin(angle)),
    )
    table = reference.table(times)
    for field, computed, value in zip(ReferenceSample._fields, table, expected, strict=True):
        # Both sides evaluate sin/cos of the same angles: rounding ~1e-15 rad.
        np.testing.assert_allclose(
            computed, value, rtol=0.0, atol=1e-13, err_msg=f"paper-exp {field} against eq. (45)"
        )
    for k in (0, 7, 48):
        sample = reference(times[k])
        for field, computed, value in zip(ReferenceSample._fields, sample, expected, strict=True):
            np.testing.assert_allclose(
                computed,
                value[k],
                rtol=0.0,
                atol=1e-13,
                err_msg=f"paper-exp {field} at t = {times[k]} s against eq. (45)",
            )


def test_paper_exp_reference_at_a_quarter_period():
    # t = 5/4 s: 2 pi t / 5 = pi/2, so q = (30, 20 + 20 sin(pi), 40 + 20) deg; velocity at t = 0 is
    # amplitude * 2 pi / 5 deg/s on joints 1 and 3 and zero on joint 2 (its cosine starts at 0).
    reference = load_scenario("paper-exp").reference
    np.testing.assert_allclose(
        np.rad2deg(reference(1.25).q),
        [30.0, 20.0, 60.0],
        atol=1e-12,
        err_msg="eq. (45) q_d(5/4 s) [deg]",
    )
    np.testing.assert_allclose(
        np.rad2deg(reference(0.0).v),
        [12.0 * np.pi, 0.0, 8.0 * np.pi],
        atol=1e-12,
        err_msg="eq. (45) q_d'(0) [deg/s]",
    )


def test_paper_sim_reference_is_eq_44_in_degrees():
    # Eq. (44) at t = 0 (sin(-pi/2) = -1) and at half the 10 s period (sin(pi/2) = 1).
    reference = load_scenario("paper-sim").reference
    np.testing.assert_allclose(
        np.rad2deg(reference(0.0).q), [0.0, 0.0, 3.0], atol=1e-12, err_msg="eq. (44) q_d(0) [deg]"
    )
    np.testing.assert_allclose(
        np.rad2deg(reference(5.0).q), [55.0, 85.0, 97.0], atol=1e-12, err_msg="eq. (44) q_d(5 s) [deg]"
    )


def test_reference_table_samples_any_callable_reference():
    # A reference that is not a SinusoidalReference goes through the one-time-at-a-time path.
    def ramp(t: float) -> ReferenceSample:
        return ReferenceSample(np.array([t, 2 * t]), np.array([1.0, 2.0]), np.zeros(2))

    times = np.linspace(0.0, 1.0, 5)
    q, v, a = reference_table(ramp, times)
    np.testing.assert_array_equal(q, np.column_stack([times, 2 * times]), err_msg="ramp q table")
    np.testing.assert_array_equal(v, np.tile([1.0, 2.0], (5, 1)), err_msg="ramp v table")
    np.testing.assert_array_equal(a, np.zeros((5, 2)), err_msg="ramp a table")
