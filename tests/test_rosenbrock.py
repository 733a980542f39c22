"""ROS2 (Rosenbrock-W, order 2, L-stable): its linear algebra, Jacobian and accuracy."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plant.dormand_prince import DormandPrince45
from nnsmc_pin.plant.integrator_table import integrator_from_table
from nnsmc_pin.plant.rosenbrock import Rosenbrock2, lu_factor, lu_solve
from nnsmc_pin.simulation.resolved_run import build_plant
from nnsmc_pin.simulation.simulator import simulate


def test_lu_solves_like_numpy(rng):
    for size in (1, 3, 6, 14):
        A = rng.normal(size=(size, size)) + 0.1 * np.eye(size)
        b = rng.normal(size=size)
        np.testing.assert_allclose(
            lu_solve(lu_factor(A), b),
            np.linalg.solve(A, b),
            rtol=1e-9,
            atol=1e-12,
            err_msg=f"LU solve against numpy, size {size}",
        )
    # Partial pivoting: a zero leading entry is no problem.
    A = np.array([[0.0, 1.0], [1.0, 1.0]])
    np.testing.assert_allclose(
        lu_solve(lu_factor(A), np.array([1.0, 2.0])),
        [1.0, 1.0],
        err_msg="LU with partial pivoting on a matrix with a zero leading entry",
    )


def exponential_decay(rate):
    """q'' = -rate q' (a stiff, linear, autonomous test problem); exact solution known."""

    def accel(t, q, v, sign=None):
        return -rate * v

    return accel


@pytest.mark.parametrize("rate", [1.0, 1e5])
def test_ros2_is_second_order_and_stable_far_beyond_the_explicit_limit(rate):
    # v(t) = v0 exp(-rate t). One step h: ROS2's stability function R(z) = (1 + (1 - 2g) z ...)
    # stays below 1 in modulus for every z < 0 (L-stable), so rate h = 1e2 does not blow up,
    # where explicit RK4 needs rate h < 2.785.
    errors = []
    for h in (0.02, 0.01):
        method = Rosenbrock2(rtol=1e3, atol=1e3, max_factor=1.0 + 1e-9)  # fixed steps
        q, v, t = np.zeros(1), np.ones(1), 0.0
        accel = exponential_decay(rate)
        for _ in range(round(0.2 / h)):
            q, v = method.advance(accel, t, t + h, q, v, accel(t, q, v))
            t += h
        errors.append(abs(v[0] - np.exp(-rate * 0.2)))
        assert abs(v[0]) < (1e-6 if rate > 1.0 else 1.0)  # L-stable: the stiff mode is damped
    if rate == 1.0:
        assert 3.0 < errors[0] / errors[1] < 5.0  # halving h divides the error by ~4: order 2


def test_jacobian_holds_the_friction_sign_at_a_velocity_reversal():
    scenario = load_scenario("paper-sim")
    robot = load_robot()
    plant = build_plant(scenario, robot)
    q = scenario.reference(0.0).q
    v = np.zeros(3)  # q_d'(0) = 0: every joint at a reversal
    tau = np.zeros(3)

    def accel(t, q_, v_, sign=None):
        return plant.accel(q_, v_, tau, sign)

    jacobian = Rosenbrock2().jacobian(accel, 0.0, q, v, accel(0.0, q, v))
    held = np.max(np.abs(jacobian))
    # The live sign would put f2 / (M delta) ~ 1e6 / 1.5e-8 into the velocity columns.
    naive = np.max(np.abs((accel(0.0, q, v + 1.5e-8) - accel(0.0, q, v)) / 1.5e-8))
    assert held < 1e-3 * naive
    np.testing.assert_array_equal(
        jacobian[:3, :3],
        0.0,
        err_msg="position block of the Jacobian held at a velocity reversal: dqdot/dq = 0",
    )
    np.testing.assert_array_equal(
        jacobian[:3, 3:],
        np.eye(3),
        err_msg="velocity block of the Jacobian at a velocity reversal: dqdot/dv = identity",
    )
    # Away from the reversal it is the derivative: a central difference of the velocity column.
    v = np.array([0.3, -0.2, 0.1])
    jacobian = Rosenbrock2().jacobian(accel, 0.0, q, v, accel(0.0, q, v))
    step = 1e-6
    for j in range(3):
        dv = np.zeros(3)
        dv[j] = step
        central = (accel(0.0, q, v + dv) - accel(0.0, q, v - dv)) / (2 * step)
        np.testing.assert_allclose(
            jacobian[3:, 3 + j],
            central,
            rtol=1e-5,
            atol=1e-3,
            err_msg=f"Jacobian column dv{j} against a central difference",
        )


def test_ros2_stays_close_to_dormand_prince_on_paper_sim():
    scenario = load_scenario("paper-sim")
    robot = load_robot()
    runs = {}
    for label, integrator in (("dp45", DormandPrince45()), ("ros2", Rosenbrock2())):
        controller = make_controller("smc", robot, scenario.dt)
        runs[label] = (simulate(scenario, controller, duration=3.0, integrator=integrator), integrator)
    (dp45, _), (ros2, method) = runs["dp45"], runs["ros2"]
    np.testing.assert_allclose(ros2.q, dp45.q, atol=2e-5, err_msg="ROS2 vs DP45")
    # One step per control period, two evaluations per step (the first is the simulator's).
    assert method.stats.accepted == 3000 and method.stats.rejected == 0
    assert method.stats.evaluations < 2 * 3000


def test_ros2_from_a_scenario_table_and_bad_options():
    method = integrator_from_table({"method": "ros2", "rtol": 1e-5, "jacobian_every": 5})
    assert isinstance(method, Rosenbrock2) and method.jacobian_every == 5
    with pytest.raises(ConfigurationError, match="jacobian_every"):
        Rosenbrock2(jacobian_every=0)
    with pytest.raises(ConfigurationError, match="unknown key 'step'"):
        integrator_from_table({"method": "ros2", "step": 1e-3})
    with pytest.raises(ConfigurationError, match="rtol"):
        Rosenbrock2(rtol=-1.0)
