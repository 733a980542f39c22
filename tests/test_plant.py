"""The true plant (payload, friction) and the RK4 integrator."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from nnsmc_pin import ConfigurationError, PayloadSchedule, load_robot, load_scenario
from nnsmc_pin.plant.friction import JointFriction
from nnsmc_pin.plant.plant import Plant
from nnsmc_pin.plant.runge_kutta import RK4_STABILITY_LIMIT, integrate
from nnsmc_pin.simulation.resolved_run import build_plant


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def paper_plant(robot):
    return build_plant(load_scenario("paper-sim"), robot)


def test_friction_value_and_sign():
    friction = JointFriction([0.002, 0.02, 0.02], [0.002, 0.02, 0.02])
    v = np.array([0.5, -0.25, 0.0])
    # f1 v + f2 sign(v), with sign(0) = 0: no Coulomb torque at rest.
    expected = np.array([0.002 * 0.5 + 0.002, 0.02 * -0.25 - 0.02, 0.0])
    np.testing.assert_allclose(
        friction.torque(v), expected, rtol=0, atol=1e-15, err_msg="tau_f = f1 v + f2 sign(v) per joint"
    )
    # Friction dissipates: it opposes every nonzero velocity.
    assert np.all(friction.torque(v)[:2] * v[:2] > 0.0)


def test_plant_subtracts_friction_that_aba_ignores(robot, paper_plant):
    q, v, tau = np.array([0.3, 0.8, 0.5]), np.array([0.4, -0.6, 0.2]), np.array([0.1, 20.0, 1.0])
    model = robot.model
    data = model.createData()
    tau_f = 0.002 * np.array([1, 10, 10]) * v + 0.002 * np.array([1, 10, 10]) * np.sign(v)
    expected = pin.aba(model, data, q, v, tau - tau_f)
    np.testing.assert_allclose(
        paper_plant.acceleration(0.0, q, v, tau),
        expected,
        rtol=1e-12,
        err_msg="plant qddot = aba(q, v, tau - tau_f)",
    )
    no_friction = pin.aba(model, data, q, v, tau)
    assert np.abs(no_friction - expected).max() > 1e-3, "friction must change the acceleration"


def test_payload_applies_only_from_the_step_time(robot, paper_plant):
    q, v, tau = np.array([0.3, 0.8, 0.5]), np.zeros(3), np.zeros(3)
    data = robot.model.createData()
    free = pin.aba(robot.model, data, q, v, tau)
    loaded_robot = robot.with_payload(2.0)
    loaded = pin.aba(loaded_robot.model, loaded_robot.model.createData(), q, v, tau)
    assert paper_plant.payload.mass_at(20.0 - 1e-9) == 0.0
    assert paper_plant.payload.mass_at(20.0) == 2.0
    np.testing.assert_allclose(
        paper_plant.acceleration(20.0 - 1e-9, q, v, tau),
        free,
        rtol=1e-12,
        err_msg="no payload before t = 20 s",
    )
    np.testing.assert_allclose(
        paper_plant.acceleration(20.0, q, v, tau),
        loaded,
        rtol=1e-12,
        err_msg="2 kg payload from t = 20 s on",
    )
    assert np.abs(loaded - free).max() > 0.1, "a 2 kg payload must change the falling arm"


def test_loading_the_payload_leaves_the_robot_model_alone(robot, paper_plant):
    mass = robot.total_mass
    inertias = [pin.Inertia(i) for i in robot.model.inertias]
    carried = []
    for payload in (0.0, 2.0, 0.0):
        paper_plant.load_payload(payload)
        carried.append(sum(i.mass for i in paper_plant.model.inertias))
    np.testing.assert_allclose(carried, [mass, mass + 2.0, mass], rtol=1e-15, err_msg="plant mass")
    assert robot.total_mass == mass and paper_plant.model is not robot.model
    for before, after in zip(inertias, robot.model.inertias):
        np.testing.assert_array_equal(before.matrix(), after.matrix(), err_msg="robot inertias")


def test_build_plant_rejects_friction_of_the_wrong_length(robot):
    scenario = load_scenario("paper-sim")
    bad = dataclasses.replace(scenario, viscous_friction=np.zeros(2), coulomb_friction=np.zeros(2))
    with pytest.raises(ConfigurationError, match="friction for 2 joints"):
        build_plant(bad, robot)


def _free_fall(plant):
    zero = np.zeros(plant.nv)
    return lambda t, q, v: plant.accel(q, v, zero)


def test_energy_is_conserved_without_friction(robot):
    """RK4 energy drift over 1 s at h = 1 ms, torque-free and friction-free.

    The arm swings about the hanging pose while joint 1 turns; the fastest rate of the motion is
    about omega = max|qddot| / max|qdot| = 500 / 22 = 23 rad/s. RK4's global error is of order
    (h omega)^4 = 3e-7, so a relative drift bound of 1e-7 holds for RK4 (measured 1e-9) while a
    second-order method, of order (h omega)^2 = 5e-4, fails it by far.
    """
    plant = Plant(robot)
    q0, v0 = np.array([0.0, 2.5, 0.6]), np.array([0.3, 0.0, 0.0])
    energy0 = sum(plant.energy(q0, v0))
    q, v = integrate(_free_fall(plant), q0, v0, 1e-3, 1000)
    assert np.abs(v).max() > 1.0, "the arm must actually move"
    drift = (sum(plant.energy(q, v)) - energy0) / abs(energy0)
    np.testing.assert_allclose(drift, 0.0, atol=1e-7, err_msg="relative energy drift over 1 s")


def test_rk4_is_fourth_order(robot):
    """Halving h divides the error by 2^4 = 16.

    Over 0.25 s of free motion from a generic state, with 64 and 128 steps (h = 3.9 and 2 ms),
    the next-order term shifts the ratio by O(h omega) ~ 1e-2, so 16 +- 10 % separates RK4 from
    any third-order (8) or second-order (4) scheme.
    """
    plant = Plant(robot)
    accel = _free_fall(plant)
    q0, v0, horizon = np.array([0.0, 1.2, -0.4]), np.array([0.5, 0.2, 0.0]), 0.25
    q_ref, v_ref = integrate(accel, q0, v0, horizon / 8192, 8192)
    errors = []
    for steps in (64, 128):
        q, v = integrate(accel, q0, v0, horizon / steps, steps)
        errors.append(np.abs(np.r_[q - q_ref, v - v_ref]).max())
    np.testing.assert_allclose(
        errors[0] / errors[1], 16.0, rtol=0.1, err_msg=f"error ratio for h -> h/2, errors {errors}"
    )


def test_rk4_stability_limit_constant():
    # |R(z)| = 1 at z = -2.785...: the boundary used to choose the continuous-mode step.
    z = -RK4_STABILITY_LIMIT
    np.testing.assert_allclose(
        abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24),
        1.0,
        rtol=1e-9,
        err_msg="RK4 amplification factor at the real-axis limit",
    )


def test_schedule_with_three_levels(robot):
    plant = Plant(robot, PayloadSchedule(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.5])))
    assert [plant.payload.mass_at(t) for t in (0.0, 0.999, 1.0, 5.0)] == [0.0, 0.0, 1.0, 0.5]
    assert plant.payload.changes(0.25, 40)[0].tolist() == [0, 4, 8]
