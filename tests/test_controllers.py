"""Controllers: shared properties, validation, the two-RNEA computed torque, SMC convergence."""

from __future__ import annotations

import inspect

import numpy as np
import pinocchio as pin
import pytest

from nnsmc_pin import ConfigurationError, ReferenceSample, RobotModel, load_robot
from nnsmc_pin.controllers import (
    CONTROLLERS,
    ComputedTorque,
    NeuralSlidingModeController,
    PDController,
    PDGravityController,
    SlidingModeController,
    controller_parameters,
    make_controller,
)

DT = 1e-3
NAMES = list(CONTROLLERS)

# Each registered controller's per-joint gains and whether zero is allowed, from the registry
# (ControllerConfig.gain_bounds: each class declares them beside the constructor that checks them),
# so a new controller needs no entry here.
GAINS = {
    name: {gain: bound == ">= 0" for gain, bound in CONTROLLERS[name].gain_bounds.items()}
    for name in NAMES
}


@pytest.fixture(scope="module")
def six_dof() -> RobotModel:
    return RobotModel(pin.buildSampleModelManipulator(), name="sample6")


def six_dof_gains(name: str) -> dict:
    """One number for all joints of each declared gain, a different one per gain (2, 3, 4, ...).

    The per-joint Table 2 defaults are the 3-joint arm's (refused on 6 joints, see
    test_per_joint_table2_default_needs_three_joints); the properties checked on the 6-joint arm
    hold for any gains, and distinct values keep a law that swaps two gains from passing.
    """
    return {gain: 2.0 + i for i, gain in enumerate(CONTROLLERS[name].gain_bounds)}


def test_every_registered_controller_declares_its_gains():
    """The tables above come from the registry: every configuration declares gains it takes."""
    for name, config in CONTROLLERS.items():
        bounds = config.gain_bounds
        assert bounds, f"{config.controller_class.__name__} declares no gain_bounds"
        assert set(bounds.values()) <= {"> 0", ">= 0"}, (name, bounds)
        unknown = set(bounds) - set(config.parameters)
        assert not unknown, f"{name}: gain_bounds names {unknown}, which its builder does not take"
        assert isinstance(make_controller(name, load_robot(), DT), config.controller_class), name


def random_state(rng, n):
    q = rng.uniform(-1.0, 1.0, n)
    v = rng.normal(size=n)
    ref = ReferenceSample(q + 0.05 * rng.normal(size=n), rng.normal(size=n), rng.normal(size=n))
    return q, v, ref


def test_names_and_registry():
    assert NAMES[:4] == ["pd", "pdg", "smc", "nnsmc"]
    for name, cls in CONTROLLERS.items():
        assert cls.name == name


def test_every_name_is_a_configuration_whose_instances_carry_it(robot):
    """Results are named by the instance's ``name``; scenario tables take the builder's gains."""
    for name, config in CONTROLLERS.items():
        controller = make_controller(name, robot, DT)
        assert controller.name == name, f"{name} builds a controller named {controller.name!r}"
        gains = tuple(inspect.signature(config).parameters)[2:]  # after robot, dt
        assert controller_parameters(name) == config.parameters == gains, name
    # One NNSMC class, three configurations; a given gain of each reaches the instance.
    nnsmc = [
        name for name in NAMES if type(make_controller(name, robot, DT)) is NeuralSlidingModeController
    ]
    assert nnsmc == ["nnsmc", "nnsmc_fd", "nnsmc_auto"]
    assert "step_fractions" in controller_parameters("nnsmc_auto")
    assert "learning_rates" not in controller_parameters("nnsmc_auto")
    for name in nnsmc:
        assert make_controller(name, robot, DT, offset_input=1.7).offset_input == 1.7, name
    with pytest.raises(ConfigurationError, match="lqr"):
        controller_parameters("lqr")


def test_unknown_controller_name(robot):
    with pytest.raises(ConfigurationError, match="pd, pdg, smc, nnsmc"):
        make_controller("lqr", robot, DT)


def test_unknown_parameter_is_a_configuration_error(robot):
    with pytest.raises(ConfigurationError, match="smc"):
        make_controller("smc", robot, DT, kp=3.0)


@pytest.mark.parametrize("name", ["pdg", "smc", "nnsmc", "super_twisting"])
def test_torque_at_rest_on_reference_is_gravity(name, robot, six_dof, rng):
    """e = 0, q' = 0, q_d' = q_d'' = 0: every model-based law reduces to G^(q).

    NNSMC's offset term -k3 K_o is set to zero here; it is checked in the next test. The two RNEA
    calls differ in rounding only: |G| < 100 N m, so 1e-10 N m is ~1e4 ulps of slack.
    """
    for model, extra in ((robot, {}), (six_dof, six_dof_gains(name))):
        if name == "nnsmc":
            extra = {**extra, "k3": 0.0}
        controller = make_controller(name, model, DT, **extra)
        for _ in range(20):
            q = rng.uniform(-np.pi, np.pi, model.nv)
            zero = np.zeros(model.nv)
            tau = controller.torque(0.0, q, zero, ReferenceSample(q.copy(), zero, zero))
            np.testing.assert_allclose(
                tau, model.gravity(q), rtol=0, atol=1e-10, err_msg=f"{name} on {model.name} at q={q}"
            )


def test_nnsmc_at_rest_adds_only_the_offset(robot, rng):
    controller = NeuralSlidingModeController(robot, DT)
    q = rng.uniform(-np.pi, np.pi, 3)
    zero = np.zeros(3)
    tau = controller.torque(0.0, q, zero, ReferenceSample(q.copy(), zero, zero))
    # Two RNEA calls against computeGeneralizedGravity differ by rounding: |G| < 100 N m, so
    # 1e-10 N m is ~1e4 ulps of slack, and 1e-7 of the offset it checks.
    np.testing.assert_allclose(
        tau, robot.gravity(q) - 0.001, atol=1e-10, err_msg="Table 2 offset gain 0.001 times K_o = 1"
    )


def test_plain_pd_at_rest_is_zero(robot, rng):
    q = rng.uniform(-np.pi, np.pi, 3)
    zero = np.zeros(3)
    tau = PDController(robot, DT).torque(0.0, q, zero, ReferenceSample(q.copy(), zero, zero))
    np.testing.assert_array_equal(
        tau, zero, err_msg="plain PD torque with zero error and zero velocity error"
    )


def test_pd_laws_eq7(robot, rng):
    q, v, ref = random_state(rng, 3)
    kp, kd = np.array([100.0, 50.0, 50.0]), np.array([10.0, 10.0, 10.0])
    expected = -kp * (q - ref.q) - kd * (v - ref.v)
    # The same products summed with the other signs: a few ulps, rtol = 1e-14.
    np.testing.assert_allclose(
        PDController(robot, DT).torque(0, q, v, ref), expected, rtol=1e-14, err_msg="PD, eq. (7)"
    )
    # Plus G^ from the same Pinocchio model, summed in another order: rounding of |G| < 100 N m
    # is ~1e-14 N m, so 1e-12 leaves a hundredfold margin.
    np.testing.assert_allclose(
        PDGravityController(robot, DT).torque(0, q, v, ref),
        expected + robot.gravity(q),
        rtol=1e-12,
        atol=1e-12,
        err_msg="PD plus gravity compensation",
    )


def test_smc_matches_eq14_with_explicit_matrices(robot, six_dof, rng):
    for model, gains in ((robot, {}), (six_dof, six_dof_gains("smc"))):
        controller = SlidingModeController(model, DT, **gains)
        lam, k, alpha = controller.slope, controller.robust_gain, controller.switching_gain
        for _ in range(20):
            q, v, ref = random_state(rng, model.nv)
            e, edot = q - ref.q, v - ref.v
            s = edot + lam * e
            expected = (
                model.coriolis_matrix(q, v) @ (ref.v - lam * e)
                + model.gravity(q)
                + model.mass_matrix(q) @ (ref.a - lam * edot)
                - alpha * np.tanh(s)
                - k * s
            )
            # Two RNEA calls against explicit M, C, G: rounding of ~1e-13 relative; a wrong
            # term is O(1), so 1e-10 is both safe and strict.
            np.testing.assert_allclose(
                controller.torque(0.0, q, v, ref),
                expected,
                rtol=1e-10,
                atol=1e-10,
                err_msg=f"eq. (14) on {model.name}",
            )


def test_coriolis_symmetric_in_velocities_and_two_rnea_identity(robot, six_dof, rng):
    """PINOCCHIO_FACTS: C(q, v) w = C(q, w) v, hence M a + C(q, v) w + G from two RNEA calls."""
    for model in (robot, six_dof):
        dynamics = ComputedTorque(model)
        for _ in range(50):
            q = rng.uniform(-np.pi, np.pi, model.nv)
            v, w, a = rng.normal(size=(3, model.nv))
            cvw = model.coriolis_matrix(q, v) @ w
            # Two matrix-vector products of O(10) entries: rounding ~1e-14 relative (rtol 1e-10),
            # atol for entries that cancel to ~0.
            np.testing.assert_allclose(
                cvw,
                model.coriolis_matrix(q, w) @ v,
                rtol=1e-10,
                atol=1e-12,
                err_msg="Christoffel C must be symmetric in its velocity arguments",
            )
            expected = model.mass_matrix(q) @ a + cvw + model.gravity(q)
            np.testing.assert_allclose(
                dynamics(q, v, w, a),
                expected,
                rtol=1e-10,
                atol=1e-10,
                err_msg=f"{model.name}: dynamics(q, v, w, a) against M a + C(q, w) v + G",
            )


def test_computed_torque_does_not_touch_robot_data(robot):
    """The plant may share the RobotModel; the controller must use its own Pinocchio data."""
    q = np.array([0.1, 0.2, 0.3])
    robot.gravity(q)
    before = robot.data.g.copy()
    SlidingModeController(robot, DT).torque(0.0, q + 1.0, np.ones(3), ReferenceSample(q, q, q))
    np.testing.assert_array_equal(
        robot.data.g,
        before,
        err_msg="SMC torque must not write the shared RobotModel's Pinocchio data (data.g)",
    )


@pytest.mark.parametrize("name", NAMES)
def test_torque_does_not_mutate(name, robot, rng):
    controller = make_controller(name, robot, DT)
    q, v, ref = random_state(rng, 3)
    gains = controller.adapted_gains()
    text = repr(controller)
    first = controller.torque(0.0, q, v, ref)
    second = controller.torque(0.0, q, v, ref)
    np.testing.assert_array_equal(first, second, err_msg=f"{name}: torque() changed the state")
    assert repr(controller) == text
    after = controller.adapted_gains()
    assert after.keys() == gains.keys()
    for key in gains:
        np.testing.assert_array_equal(after[key], gains[key], err_msg=f"{name}.{key}")


@pytest.mark.parametrize("name", NAMES)
def test_torque_jumps_declares_what_update_does(name, robot, rng):
    """``torque_jumps`` (the continuous-mode integrator restarts on it) tells the truth: after five
    ``update()`` calls at tracking errors of 0.1-0.3 rad (outside every dead zone), the torque at
    other seeded states is bitwise unchanged for a law that declares False, and changed for one
    that declares True."""
    controller = make_controller(name, robot, DT)
    probes = [random_state(rng, 3) for _ in range(5)]
    before = [controller.torque(0.0, *probe) for probe in probes]
    _, v, ref = random_state(rng, 3)
    for k in range(5):  # moving samples, so that a finite-difference sensitivity sees data
        q_far = ref.q + rng.uniform(0.1, 0.3, 3) * rng.choice((-1.0, 1.0), 3)
        controller.update(k * DT, q_far, v, ref, controller.torque(k * DT, q_far, v, ref))
    after = [controller.torque(0.0, *probe) for probe in probes]
    changed = any(np.any(b != a) for b, a in zip(before, after))
    assert changed == controller.torque_jumps, (name, controller.torque_jumps)


@pytest.mark.parametrize("name", NAMES)
def test_torque_shape_and_n_joints(name, six_dof, rng):
    controller = make_controller(name, six_dof, DT, **six_dof_gains(name))
    q, v, ref = random_state(rng, 6)
    tau = controller.torque(0.0, q, v, ref)
    assert tau.shape == (6,) and np.all(np.isfinite(tau))


@pytest.mark.parametrize("name", NAMES)
def test_repr_shows_gains(name, robot):
    text = repr(make_controller(name, robot, DT))
    for gain in GAINS[name]:
        assert f"{gain}=" in text, text


BAD_DT = [0.0, -1e-3, float("nan"), float("inf"), "1e-3", True, None]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dt", BAD_DT)
def test_bad_dt(name, dt, robot):
    with pytest.raises(ConfigurationError, match="dt"):
        make_controller(name, robot, dt)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dt", BAD_DT)
def test_bad_dt_from_the_class_itself(name, dt, robot):
    """Not only through make_controller, which turns a TypeError into a ConfigurationError."""
    with pytest.raises(ConfigurationError, match="dt"):
        CONTROLLERS[name](robot, dt)


BAD_VALUES = {
    "wrong shape": [1.0, 2.0],
    "matrix": [[1.0, 2.0, 3.0]],
    "negative": [1.0, -2.0, 3.0],
    "nan": [1.0, float("nan"), 3.0],
    "inf": float("inf"),
    "text": "fast",
}


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("case", list(BAD_VALUES))
def test_bad_gains(name, case, robot):
    for gain in GAINS[name]:
        with pytest.raises(ConfigurationError, match=gain):
            make_controller(name, robot, DT, **{gain: BAD_VALUES[case]})


@pytest.mark.parametrize("name", NAMES)
def test_zero_gain_only_where_allowed(name, robot):
    for gain, allowed in GAINS[name].items():
        if allowed:
            make_controller(name, robot, DT, **{gain: 0.0})
        else:
            with pytest.raises(ConfigurationError, match=gain):
                make_controller(name, robot, DT, **{gain: 0.0})


def test_scalar_gain_broadcasts(robot):
    controller = SlidingModeController(robot, DT, slope=4.0)
    np.testing.assert_array_equal(
        controller.slope, [4.0, 4.0, 4.0], err_msg="scalar slope broadcast to every joint"
    )


@pytest.mark.parametrize("name", NAMES)
def test_per_joint_table2_default_needs_three_joints(name, six_dof):
    with pytest.raises(ConfigurationError, match="3-joint"):
        make_controller(name, six_dof, DT)


def test_smc_exact_model_drives_s_to_zero(robot):
    """Exact model, no friction, no payload: V = s^T M s / 2 decreases monotonically, eq. (15).

    The controller is evaluated at every integrator step (continuous-time law), semi-implicit
    Euler with h = 1e-4 s. In continuous time dV/dt = -s^T (alpha tanh s + K s) < 0; the
    integrator's O(h^2) error per step is far below the per-step decrease h s^T K s, so every
    step must decrease V. The pose stays away from the vertical arm, where m11 ~ 5e-4 kg m^2 makes
    the explicit step h K / m11 > 2 unstable (that is the simulator's concern, not the law's).
    dV/dt <= -s^T K s <= -2 (min K / max eig M) V = -2 (12.5 / 3.9) V, so after 2 s
    V < exp(-12.8) V0 ~ 2.8e-6 V0; e follows s with rate lambda >= 10 1/s, so |e| ends far
    below 1e-3 of its initial 0.1 rad.
    """
    h, steps = 1e-4, 20000
    controller = SlidingModeController(robot, h)
    center = np.array([0.5, 0.8, 0.6])

    def reference(t):
        w = 2.0 * np.pi / 4.0
        return ReferenceSample(
            center + 0.1 * np.sin(w * t), 0.1 * w * np.cos(w * t), -0.1 * w**2 * np.sin(w * t)
        )

    q, v = center + np.array([0.1, -0.1, 0.1]), np.zeros(3)
    lyapunov = []
    for k in range(steps):
        ref = reference(k * h)
        s = controller.sliding_surface(q, v, ref)
        lyapunov.append(0.5 * s @ robot.mass_matrix(q) @ s)
        tau = controller.torque(k * h, q, v, ref)
        v = v + h * robot.forward_dynamics(q, v, tau)
        q = q + h * v
    lyapunov = np.array(lyapunov)
    increases = np.flatnonzero(np.diff(lyapunov) > 1e-12 * lyapunov[:-1])
    assert increases.size == 0, f"V increased at steps {increases[:10]}: {lyapunov[increases[:10]]}"
    error = q - reference(steps * h).q
    # |e| decays with V (see the docstring) from 0.1 rad to far below 1e-4 rad.
    np.testing.assert_allclose(error, 0.0, atol=1e-4, err_msg="SMC with the exact model must converge")
    assert lyapunov[-1] < np.exp(-2.0 * 12.5 / 3.9 * steps * h) * lyapunov[0]


def test_controllers_public_names():
    import nnsmc_pin.controllers as controllers

    namespace: dict[str, object] = {}
    exec("from nnsmc_pin.controllers import *", namespace)
    assert [name for name in controllers.__all__ if name not in namespace] == []
    assert list(controllers.__all__) == sorted(controllers.__all__)
