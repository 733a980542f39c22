"""Baselines beyond the paper: Slotine-Li, adaptive-gain SMC, NNSMC sensitivity variants, registry."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from nnsmc_pin import ConfigurationError, ReferenceSample, load_scenario
from nnsmc_pin.controllers import (
    BASELINES,
    CONTROLLERS,
    PAPER_CONTROLLERS,
    AdaptiveSlidingModeController,
    FiniteDifferenceNNSMC,
    FiniteDifferenceSensitivity,
    GradientAdaptation,
    NeuralSlidingModeController,
    SlotineLiController,
    make_controller,
)
from nnsmc_pin.controllers.pseudo_inertia import (
    PARAMETERS_PER_BODY,
    is_consistent,
    parameters_from_pseudo_inertia,
    project_consistent,
    pseudo_inertia,
)
from nnsmc_pin.metrics import tracking_metrics
from nnsmc_pin.simulation.resolved_run import build_plant
from nnsmc_pin.simulation.simulator import simulate

DT = 1e-3
PAYLOAD_TIME = 10.0  # [s], paper-exp
DURATION = 14.0  # [s]: 4 s after the payload step, enough for the adaptation to act


def random_state(rng, n):
    return tuple(rng.uniform(-1.5, 1.5, n) for _ in range(4))


# --- Slotine-Li: regressor and projection ---------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_regressor_gives_M_ar_plus_C_v_vr_plus_G(robot, seed):
    rng = np.random.default_rng(seed)
    controller = SlotineLiController(robot, DT)
    q, v, v_r, a_r = random_state(rng, robot.nv)
    M, C, G = robot.mass_matrix(q), robot.coriolis_matrix(q, v), robot.gravity(q)
    expected = M @ a_r + C @ v_r + G
    # Both sides are sums of O(10) N m terms in double precision.
    np.testing.assert_allclose(
        controller.regressor(q, v, v_r, a_r) @ controller.parameters,
        expected,
        atol=1e-11,
        err_msg="Y(q, v, v_r, a_r) theta must equal M a_r + C(q, v) v_r + G (Christoffel C)",
    )


@pytest.mark.parametrize("seed", range(3))
def test_regressor_with_nominal_parameters_is_the_nominal_rnea(robot, seed):
    rng = np.random.default_rng(seed)
    controller = SlotineLiController(robot, DT)
    q, v, _, a = random_state(rng, robot.nv)
    # As above: sums of O(10) N m terms, rounding ~1e-14 N m each.
    np.testing.assert_allclose(
        controller.regressor(q, v, v, a) @ controller.parameters,
        pin.rnea(robot.model, robot.model.createData(), q, v, a),
        atol=1e-11,
        err_msg="with v_r = v, a_r = a the regressor is the RNEA's",
    )


def test_initial_parameters_are_the_nominal_model_unchanged(robot):
    controller = SlotineLiController(robot, DT)
    nominal = np.concatenate(
        [robot.model.inertias[j].toDynamicParameters() for j in range(1, robot.model.njoints)]
    )
    # The point-mass links have a rank-1 pseudo-inertia, on the boundary: projection leaves it.
    np.testing.assert_array_equal(
        controller.parameters,
        nominal,
        err_msg="Slotine-Li initial parameters against the nominal model's dynamic parameters",
    )
    assert is_consistent(controller.parameters)


def test_frozen_slotine_li_equals_smc_without_switching(robot, rng):
    controller = SlotineLiController(robot, DT)
    smc = make_controller("smc", robot, DT, switching_gain=0.0)
    for _ in range(5):
        q, v, qd, vd = random_state(rng, robot.nv)
        ref = ReferenceSample(qd, vd, rng.uniform(-1, 1, robot.nv))
        # Regressor times parameters against two RNEA calls: the same sums of O(10-100) N m
        # terms in another order, rounding ~1e-13 N m; a wrong term would be O(1) N m.
        np.testing.assert_allclose(
            controller.torque(0.0, q, v, ref),
            smc.torque(0.0, q, v, ref),
            atol=1e-10,
            err_msg="with nominal parameters Y theta - K_D s is eq. (14) with alpha = 0",
        )


@pytest.mark.parametrize("seed", range(4))
def test_projection_keeps_estimates_consistent_under_adversarial_updates(robot, seed):
    rng = np.random.default_rng(seed)
    controller = SlotineLiController(robot, DT, adaptation_gain=1e3, min_mass=0.01)
    parameters = controller.parameters.copy()
    for _ in range(50):
        parameters += rng.normal(scale=10.0, size=parameters.shape)
        project_consistent(parameters, min_mass=0.01)
        eigenvalues = np.linalg.eigvalsh(pseudo_inertia(parameters))
        # Eigen-reconstruction of 4x4 matrices with entries up to ~1e3: relative roundoff 1e-13.
        scale = np.abs(eigenvalues).max()
        assert eigenvalues.min() >= -1e-12 * scale, f"pseudo-inertia eigenvalues {eigenvalues}"
        masses = parameters[::PARAMETERS_PER_BODY]
        assert np.all(masses >= 0.01 - 1e-12), f"masses {masses}"
        for body in parameters.reshape(-1, PARAMETERS_PER_BODY):
            inertia = pin.Inertia.FromDynamicParameters(body)
            about_com = np.linalg.eigvalsh(inertia.inertia)
            assert about_com.min() >= -1e-9 * max(1.0, about_com.max()), (
                f"inertia about the COM {about_com} must be positive semi-definite"
            )
    # The same through the controller's own update, with absurd surface errors.
    for _ in range(50):
        q, v, qd, vd = random_state(rng, robot.nv)
        ref = ReferenceSample(qd, vd + rng.normal(scale=100.0, size=robot.nv), np.zeros(robot.nv))
        controller.update(0.0, q, v, ref, np.zeros(robot.nv))
        assert is_consistent(controller.parameters, tolerance=1e-9)
        assert np.all(controller.masses() >= 0.01 - 1e-12)


def random_boxes(rng, count):
    """Solid boxes at random placements: physically realizable bodies. Shape (count, 10)."""
    bodies = []
    for _ in range(count):
        box = pin.Inertia.FromBox(rng.uniform(0.1, 5.0), *rng.uniform(0.01, 0.5, 3))
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
        bodies.append(placement.act(box).toDynamicParameters())
    return np.array(bodies)


def test_pseudo_inertia_of_a_point_mass_is_m_times_the_outer_product_of_its_position(rng):
    # A point mass m at c: Sigma = int r r^T dm = m c c^T, h = m c, so J = m [c; 1][c; 1]^T.
    for _ in range(5):
        mass, com = rng.uniform(0.1, 5.0), rng.normal(size=3)
        parameters = pin.Inertia(mass, com, np.zeros((3, 3))).toDynamicParameters()
        lever = np.append(com, 1.0)
        np.testing.assert_allclose(
            pseudo_inertia(parameters)[0],
            mass * np.outer(lever, lever),
            rtol=1e-14,
            atol=1e-14,
            err_msg=f"pseudo-inertia of a point mass {mass} kg at {com} m",
        )


def test_pseudo_inertia_round_trips_to_the_same_body(rng):
    bodies = random_boxes(rng, 6)
    J = pseudo_inertia(bodies)
    # Entries O(1-10) (kg m^2, kg m, kg) through sums of three terms: relative rounding ~1e-15.
    np.testing.assert_allclose(
        parameters_from_pseudo_inertia(J),
        bodies.reshape(-1),
        rtol=1e-13,
        atol=1e-14,
        err_msg="dynamic parameters -> pseudo-inertia -> dynamic parameters",
    )
    for body, back in zip(bodies, parameters_from_pseudo_inertia(J).reshape(-1, PARAMETERS_PER_BODY)):
        assert pin.Inertia.FromDynamicParameters(back).isApprox(
            pin.Inertia.FromDynamicParameters(body), 1e-12
        ), f"Inertia -> PseudoInertia -> Inertia changed the body {body}"


def test_pseudo_inertia_is_positive_definite_exactly_for_physical_bodies(rng):
    for body in random_boxes(rng, 6):
        assert np.linalg.eigvalsh(pseudo_inertia(body)[0]).min() > 0.0, f"box {body}"
        assert is_consistent(body), f"box {body}"
    # Principal moments about the COM (1, 1, 3) kg m^2: positive definite, but I_zz > I_xx + I_yy
    # breaks the triangle inequality, so no mass density has them (Sigma_zz = (1 + 1 - 3) / 2 < 0).
    impossible = pin.Inertia(1.0, np.zeros(3), np.diag([1.0, 1.0, 3.0])).toDynamicParameters()
    assert np.linalg.eigvalsh(pseudo_inertia(impossible)[0]).min() == pytest.approx(-0.5)
    assert not is_consistent(impossible)
    negative_mass = pin.Inertia(-1.0, np.zeros(3), np.diag([1.0, 1.0, 1.0])).toDynamicParameters()
    assert not is_consistent(negative_mass)


def test_consistent_parameters_are_left_bit_for_bit(robot, rng):
    # Physically realizable, strictly inside the set.
    parameters = random_boxes(rng, 4).reshape(-1)
    before = parameters.copy()
    project_consistent(parameters)
    np.testing.assert_array_equal(
        parameters,
        before,
        err_msg="projection of physically consistent parameters must leave them bit for bit",
    )


def test_slotine_li_update_is_the_projected_euler_step(robot, rng):
    controller = SlotineLiController(robot, DT)
    q, v, qd, vd = random_state(rng, robot.nv)
    ref = ReferenceSample(qd, vd, np.zeros(robot.nv))
    s = controller.sliding_surface(q, v, ref)
    Y = controller.regressor(q, v, ref.v - controller.slope * (q - ref.q), -controller.slope * (v - vd))
    expected = controller.parameters - DT * controller.adaptation_gain * (Y.T @ s)
    # The point-mass estimate is on the boundary J >= 0: a generic step leaves it and is projected.
    assert not is_consistent(expected)
    controller.update(0.0, q, v, ref, np.zeros(robot.nv))
    # The test builds Y from v_r = q_d' - Lambda e, the controller from s: the steps differ by
    # rounding (~1e-16 relative), which the projection's eigen-decomposition carries through;
    # rtol = 1e-12 leaves a wide margin, atol covers the parameters that stay 0.
    np.testing.assert_allclose(
        controller.parameters,
        project_consistent(expected.copy()),
        rtol=1e-12,
        atol=1e-15,
        err_msg="one Euler step of -Gamma Y^T s, then the projection",
    )
    assert is_consistent(controller.parameters)


# --- Closed loop on paper-exp ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def paper_exp_runs():
    from nnsmc_pin import load_robot

    scenario = load_scenario("paper-exp")
    robot = load_robot(scenario.robot)
    plant = build_plant(scenario, robot)
    runs = {}
    for label, name, frozen in (
        ("smc", "smc", False),
        ("slotine_li", "slotine_li", False),
        ("slotine_li_frozen", "slotine_li", True),
        ("asmc", "asmc", False),
        ("nnsmc", "nnsmc", False),
        ("nnsmc_fd", "nnsmc_fd", False),
        ("nnsmc_frozen", "nnsmc", True),
    ):
        controller = make_controller(name, robot, scenario.dt)
        runs[label] = simulate(
            scenario, controller, plant=plant, duration=DURATION, freeze_adaptation=frozen
        )
    return runs


def after_payload(result):
    return tracking_metrics(result, PAYLOAD_TIME, np.inf).rmse


def test_slotine_li_adapts_to_the_unknown_payload(paper_exp_runs):
    adapted = after_payload(paper_exp_runs["slotine_li"])
    frozen = after_payload(paper_exp_runs["slotine_li_frozen"])
    smc = after_payload(paper_exp_runs["smc"])
    # Measured over [10, 14) s: adapted [1.5e-3, 8.3e-3, 2.3e-3] rad, frozen [1.2e-3, 4.2e-2,
    # 1.3e-2]. Joint 1 (no gravity load) is transiently a little worse while the estimates move;
    # over [10, 20) s it is better too (1.4e-3 against 3.3e-3).
    for label, other in (("frozen", frozen), ("SMC", smc)):
        assert np.all(adapted[1:] < 0.3 * other[1:]), f"adapted {adapted} vs {label} {other}"
        assert np.linalg.norm(adapted) < 0.3 * np.linalg.norm(other), f"{adapted} vs {other}"


def test_slotine_li_payload_body_mass_moves_toward_the_truth(paper_exp_runs):
    mass = paper_exp_runs["slotine_li"].gains["mass"]
    t = paper_exp_runs["slotine_li"].t
    before = mass[t < PAYLOAD_TIME][-1]
    # Body 3 carries the 2 kg payload at its tool: 5 kg nominal, 7 kg true. The trajectory does not
    # excite every parameter, so the estimate need not converge: it reaches about 5.9 kg by 14 s
    # (and stays near 6 kg at 20 s) while the first moment and inertia absorb the rest.
    # 0.05 kg: 1 % of the nominal 5 kg, far below the 2 kg payload the estimate must then see.
    np.testing.assert_allclose(before[2], 5.0, atol=0.05, err_msg="no payload, no mass change")
    assert 5.5 < mass[-1, 2] < 7.5, f"payload body mass estimate {mass[-1, 2]} kg (true 7 kg)"
    assert np.all(np.isfinite(mass)) and np.all(mass > 0.0)


def test_asmc_reduces_post_payload_error_relative_to_smc(paper_exp_runs):
    adapted, smc = after_payload(paper_exp_runs["asmc"]), after_payload(paper_exp_runs["smc"])
    # Measured: [1.6e-3, 2.5e-2, 6.7e-3] against [3.3e-3, 4.8e-2, 1.3e-2].
    assert np.all(adapted < 0.8 * smc), f"ASMC {adapted} vs SMC {smc}"
    alpha = paper_exp_runs["asmc"].gains["alpha"]
    controller = make_controller("asmc", _robot(), DT)
    assert np.all(alpha <= controller.max_switching_gain + 1e-12)
    assert np.all(alpha[-1] > alpha[0]), "the payload's error must raise the switching gain"


@pytest.mark.parametrize("name", ["nnsmc", "nnsmc_fd"])
def test_both_sensitivities_run_on_paper_exp_and_adapt(paper_exp_runs, name):
    result = paper_exp_runs[name]
    assert np.all(np.isfinite(result.tau)) and np.all(np.abs(result.error) < np.deg2rad(5.0))
    adapted, frozen = after_payload(result), after_payload(paper_exp_runs["nnsmc_frozen"])
    # Measured over [10, 14) s: nnsmc [1.2e-3, 1.0e-2, 1.7e-3], nnsmc_fd [1.2e-3, 1.3e-2, 6.8e-3],
    # frozen [1.2e-3, 4.2e-2, 1.3e-2] rad. Joint 1 carries no gravity load and hardly changes.
    assert np.all(adapted[1:] < 0.6 * frozen[1:]), f"{name} {adapted} vs frozen {frozen}"
    assert adapted[0] < 1.1 * frozen[0], f"{name} {adapted} vs frozen {frozen}"


def _robot():
    from nnsmc_pin import load_robot

    return load_robot()


# --- Adaptive-gain SMC: the law ------------------------------------------------------------------


def test_asmc_gain_grows_with_error_and_stops_in_the_dead_zone(robot):
    controller = AdaptiveSlidingModeController(
        robot, DT, adaptation_rate=100.0, dead_zone=0.05, max_switching_gain=50.0
    )
    zero = np.zeros(robot.nv)
    q = np.array([0.1, 0.5, 0.8])
    small, large = np.array([0.01, 0.0, -0.02]), np.array([0.2, -0.4, 0.3])
    start = controller.switching_gain.copy()
    controller.update(0.0, q, large, ReferenceSample(q, zero, zero), zero)
    np.testing.assert_allclose(
        controller.switching_gain, start + DT * 100.0 * np.abs(large), err_msg="alpha' = gamma |s|"
    )
    grown = controller.switching_gain.copy()
    for _ in range(100):
        controller.update(0.0, q, small, ReferenceSample(q, zero, zero), zero)
    np.testing.assert_array_equal(controller.switching_gain, grown, err_msg="dead zone: no change")
    controller.reset()
    np.testing.assert_array_equal(
        controller.switching_gain, start, err_msg="reset() must restore the initial switching gain alpha"
    )


def test_asmc_decreases_inside_the_band_with_plestan_law(robot):
    controller = AdaptiveSlidingModeController(
        robot,
        DT,
        switching_gain=5.0,
        adaptation_rate=100.0,
        dead_zone=0.05,
        decrease=True,
        min_switching_gain=1.0,
        max_switching_gain=20.0,
    )
    zero = np.zeros(robot.nv)
    q, small = np.array([0.1, 0.5, 0.8]), np.array([0.01, 0.02, -0.03])
    controller.update(0.0, q, small, ReferenceSample(q, zero, zero), zero)
    np.testing.assert_allclose(
        controller.switching_gain,
        5.0 - DT * 100.0 * np.abs(small),
        err_msg="inside the band alpha decreases at gamma |s|",
    )
    for _ in range(10000):
        controller.update(0.0, q, small, ReferenceSample(q, zero, zero), zero)
    np.testing.assert_allclose(controller.switching_gain, 1.0, err_msg="held at alpha_min")


def test_asmc_gain_is_bounded_under_adversarial_errors(robot, rng):
    controller = AdaptiveSlidingModeController(robot, DT, adaptation_rate=1e6)
    zero = np.zeros(robot.nv)
    for _ in range(200):
        q, v = rng.normal(scale=10.0, size=(2, robot.nv))
        controller.update(0.0, q, v, ReferenceSample(zero, zero, zero), zero)
        assert np.all(controller.switching_gain <= controller.max_switching_gain)
        assert np.all(controller.switching_gain >= controller.min_switching_gain)
    np.testing.assert_allclose(
        controller.max_switching_gain, controller.robust_gain, err_msg="default alpha_max = K phi"
    )


# --- Properties over every controller --------------------------------------------------------------


def test_registry_order_and_groups():
    assert list(CONTROLLERS)[:4] == ["pd", "pdg", "smc", "nnsmc"]
    assert PAPER_CONTROLLERS == ("pd", "pdg", "smc", "nnsmc")
    assert set(BASELINES) == {"slotine_li", "asmc", "nnsmc_fd", "nnsmc_auto", "super_twisting"}
    assert tuple(CONTROLLERS) == PAPER_CONTROLLERS + BASELINES
    for name, cls in CONTROLLERS.items():
        assert cls.name == name


@pytest.mark.parametrize("name", BASELINES)
def test_torque_is_pure_and_reset_restores_state(robot, rng, name):
    controller = make_controller(name, robot, DT)
    assert repr(controller).startswith(type(controller).__name__)
    q, v, qd, vd = random_state(rng, robot.nv)
    ref = ReferenceSample(qd, vd, np.zeros(robot.nv))
    initial = controller.adapted_gains()
    first = controller.torque(0.0, q, v, ref)
    np.testing.assert_array_equal(
        controller.torque(0.0, q, v, ref),
        first,
        err_msg="torque() must be pure: a second call gives the same torque",
    )
    for k in range(20):
        controller.update(k * DT, q, v, ref, first)
    controller.reset()
    np.testing.assert_array_equal(
        controller.torque(0.0, q, v, ref), first, err_msg="torque after reset() against the first torque"
    )
    for key, value in initial.items():
        np.testing.assert_array_equal(
            controller.adapted_gains()[key], value, err_msg=f"adapted gain {key} after reset()"
        )
        assert value.shape == (robot.nv,)


@pytest.mark.parametrize("name", ["slotine_li", "asmc", "super_twisting"])
def test_at_rest_on_the_reference_torque_is_gravity(robot, rng, name):
    controller = make_controller(name, robot, DT)
    q = rng.uniform(-1, 1, robot.nv)
    zero = np.zeros(robot.nv)
    # Another Pinocchio algorithm for the same G(q): rounding of |G| < 100 N m, ~1e-14 N m.
    np.testing.assert_allclose(
        controller.torque(0.0, q, zero, ReferenceSample(q, zero, zero)),
        robot.gravity(q),
        atol=1e-12,
        err_msg=f"{name} at rest on the reference",
    )


@pytest.mark.parametrize(
    ("name", "kwargs", "match"),
    [
        ("slotine_li", {"damping": -1.0}, "damping"),
        ("slotine_li", {"adaptation_gain": [1.0, 2.0]}, "adaptation_gain"),
        ("slotine_li", {"min_mass": -1.0}, "min_mass"),
        ("asmc", {"dead_zone": np.nan}, "dead_zone"),
        ("asmc", {"switching_gain": 100.0}, "switching_gain"),
        ("asmc", {"boundary_layer": 0.0}, "boundary_layer"),
        ("nnsmc_fd", {"sensitivity": object()}, "learning_rates"),
    ],
)
def test_bad_parameters_raise(robot, name, kwargs, match):
    with pytest.raises(ConfigurationError, match=match):
        make_controller(name, robot, DT, **kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"min_mass": "x"},
        {"min_mass": True},
        {"min_mass": float("nan")},
        {"min_eigenvalue": "0"},
        {"min_eigenvalue": float("inf")},
    ],
)
def test_slotine_li_scalar_parameters_are_checked(robot, kwargs):
    """Straight from the class: make_controller would hide a raw TypeError."""
    with pytest.raises(ConfigurationError, match=next(iter(kwargs))):
        SlotineLiController(robot, DT, **kwargs)


def test_nnsmc_fd_defaults(robot):
    controller = make_controller("nnsmc_fd", robot, DT)
    assert type(controller) is NeuralSlidingModeController, "a configuration, not a subclass"
    assert controller.name == "nnsmc_fd"
    assert isinstance(controller.sensitivity, FiniteDifferenceSensitivity)
    assert type(controller.adaptation) is GradientAdaptation
    direct = FiniteDifferenceNNSMC(robot, DT)
    assert direct.name == "nnsmc_fd"
    np.testing.assert_array_equal(
        direct.adaptation.learning_rates,
        controller.adaptation.learning_rates,
        err_msg="FiniteDifferenceNNSMC(...) against make_controller('nnsmc_fd', ...)",
    )
    model_rates = make_controller("nnsmc", robot, DT).adaptation.learning_rates
    # Rescaled by dt^2 / (2 M_ref bound) = 5e-4 at dt = 1 ms, bound = 1e-3 rad/(N m).
    np.testing.assert_allclose(
        controller.adaptation.learning_rates, 5e-4 * model_rates, err_msg="finite-difference rates"
    )


# --- n-joint robots ----------------------------------------------------------------------------------

UR5_K = [34.0, 54.0, 17.0, 4.8, 5.1, 0.34]
UR5_NNSMC = {"lambda1": 10.0, "lambda2": 1.0, "k1": UR5_K, "k2": 0.01, "k3": 0.001}
UR5_GAINS = {
    "slotine_li": {"slope": 10.0, "damping": UR5_K},
    "asmc": {"slope": 10.0, "robust_gain": UR5_K, "switching_gain": 0.01},
    "nnsmc_fd": UR5_NNSMC,
    "nnsmc_auto": UR5_NNSMC,
    # k1, k2 scaled with the joints' K: the wrist's inertias are ~100 times the shoulder's smaller.
    "super_twisting": {
        "slope": 10.0,
        "robust_gain": UR5_K,
        "k1": [0.1 * k for k in UR5_K],
        "k2": UR5_K,
    },
}


@pytest.fixture(scope="module")
def ur5():
    pytest.importorskip("example_robot_data")
    from nnsmc_pin import load_robot

    scenario = load_scenario("ur5-sim")
    return scenario, load_robot(scenario.robot)


@pytest.mark.parametrize("name", ["slotine_li", "asmc", "nnsmc_fd", "super_twisting"])
def test_defaults_on_other_robots_ask_for_gains(ur5, name):
    _, robot = ur5
    with pytest.raises(ConfigurationError, match="Pass"):
        make_controller(name, robot, DT)


@pytest.mark.parametrize("name", BASELINES)
def test_baselines_track_on_ur5_with_given_gains(ur5, name):
    scenario, robot = ur5
    controller = make_controller(name, robot, scenario.dt, **UR5_GAINS[name])
    # 11 s: 1 s past the payload step; every baseline stays within 5 deg (measured <= 2 deg).
    result = simulate(scenario, controller, plant=build_plant(scenario, robot), duration=11.0)
    worst = np.abs(result.error).max(axis=0)
    assert np.all(worst < np.deg2rad(5.0)), f"{name}: max |e| {np.rad2deg(worst)} deg"
    for key, value in result.gains.items():
        assert value.shape == (result.t.size, robot.nv), key
