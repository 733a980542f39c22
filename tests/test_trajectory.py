"""Reference trajectories: derivatives by finite differences, and the vectorized table."""

from __future__ import annotations

import numpy as np

from nnsmc_pin import load_scenario
from nnsmc_pin.trajectory import reference_table


def test_velocity_and_acceleration_are_derivatives():
    reference = load_scenario("paper-sim").reference
    h = 1e-5
    for t in np.linspace(0.0, 40.0, 17):
        before, now, after = reference(t - h), reference(t), reference(t + h)
        # Central differences: error h^2/6 |q'''| ~ 1e-11 rad/s for these 0.1 Hz sinusoids.
        np.testing.assert_allclose(now.v, (after.q - before.q) / (2 * h), atol=1e-8, err_msg=f"t={t}")
        np.testing.assert_allclose(now.a, (after.v - before.v) / (2 * h), atol=1e-8, err_msg=f"t={t}")


def test_table_equals_samples_for_sinusoids_and_other_references():
    reference = load_scenario("paper-exp").reference
    times = np.linspace(0.0, 5.0, 11)
    samples = [reference(t) for t in times]
    for table in (
        reference.table(times),
        reference_table(reference, times),
        reference_table(lambda t: reference(t), times),
    ):
        for i in range(3):
            np.testing.assert_allclose(table[i], [s[i] for s in samples], rtol=1e-13, atol=1e-13)


def test_paper_sim_reference_is_eq_44_in_degrees():
    reference = load_scenario("paper-sim").reference
    np.testing.assert_allclose(np.rad2deg(reference(0.0).q), [0.0, 0.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(np.rad2deg(reference(5.0).q), [55.0, 85.0, 97.0], atol=1e-12)
