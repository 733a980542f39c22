"""The compiled kernel against the Python loop, which is its specification.

Tolerances. Both engines do the same floating-point operations in the same order, through the same
Pinocchio library, except for a few reductions (the Dormand-Prince stage sums, ``Y theta``) whose
summation order differs, and numpy's vectorized ``tanh`` may differ from libm's by an ulp; runs then
agree to about 1e-12 after 40 s of paper-sim with Dormand-Prince, to about 1e-9 with ROS2, whose
linear solves near the vertical pose amplify such differences. We assert 1e-9 on positions [rad]
and velocities [rad/s], 1e-9 of the run's peak torque on torques (1e-10 relative: peaks reach
60 N m), and 1e-9 relative on the logged weights. With
encoder quantization a 1e-16 difference can move a reading across a count boundary, after which
the runs differ by one count (3e-4 rad), so the quantized case is compared over a short window
(and the unquantized noise and filter over a long one).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.registry import CONTROLLERS, make_controller
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError
from nnsmc_pin.simulation import native
from nnsmc_pin.simulation.experiment import controller_options, controller_run
from nnsmc_pin.simulation.integrators import DormandPrince45, FixedStepRK4
from nnsmc_pin.simulation.measurement import MeasurementModel
from nnsmc_pin.simulation.plant import JointFriction, Plant
from nnsmc_pin.simulation.rosenbrock import Rosenbrock2
from nnsmc_pin.simulation.simulator import choose_engine, execute, execute_many, simulate
from nnsmc_pin.simulation.spec import build_plant

ATOL = 1e-9
RTOL = 1e-9


def both_engines(scenario, name, robot=None, **kwargs):
    """Run ``name`` on ``scenario`` with each engine, each time with a fresh controller."""
    robot = robot or load_robot(scenario.robot)
    results = {}
    for engine in ("native", "python"):
        controller = make_controller(name, robot, scenario.dt, **controller_options(scenario, name))
        plant = build_plant(scenario, robot)
        results[engine] = (
            simulate(scenario, controller, plant=plant, engine=engine, **kwargs),
            controller,
        )
    return results


def assert_same_run(native_result, python_result, label):
    torque_scale = max(1.0, float(np.max(np.abs(python_result.tau))))
    for signal in ("q", "v", "tau", "q_ref", "payload_mass"):
        np.testing.assert_allclose(
            getattr(native_result, signal),
            getattr(python_result, signal),
            rtol=0.0,
            atol=ATOL * (torque_scale if signal == "tau" else 1.0),
            err_msg=f"{label}: {signal}",
        )
    for signal in ("q_measured", "v_measured"):
        expected = getattr(python_result, signal)
        if expected is None:
            assert getattr(native_result, signal) is None, f"{label}: {signal}"
        else:
            np.testing.assert_allclose(
                getattr(native_result, signal), expected, atol=ATOL, err_msg=f"{label}: {signal}"
            )
    assert sorted(native_result.gains) == sorted(python_result.gains), label
    for name, expected in python_result.gains.items():
        scale = np.max(np.abs(expected))
        np.testing.assert_allclose(
            native_result.gains[name], expected, rtol=0.0, atol=RTOL * scale, err_msg=f"{label}: {name}"
        )


def assert_same_stats(native_stats, python_stats):
    """The same steps, accepted and rejected; their sizes (set by error norms, which are
    differences of nearly equal numbers) to 1e-6."""
    counts = ("accepted", "rejected", "evaluations")
    assert [getattr(native_stats, c) for c in counts] == [getattr(python_stats, c) for c in counts]
    for bound in ("smallest_step", "largest_step"):
        np.testing.assert_allclose(
            getattr(native_stats, bound), getattr(python_stats, bound), rtol=1e-6, err_msg=bound
        )


CASES = [
    ("paper-sim", 2.0),  # continuous, Dormand-Prince, through the near-vertical window at t = 0
    ("paper-exp", 3.0),  # sampled at 1 kHz, RK4 substeps
]


@pytest.mark.parametrize("scenario_name, duration", CASES)
@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_native_equals_python_for_every_controller(scenario_name, duration, name):
    scenario = load_scenario(scenario_name)
    runs = both_engines(scenario, name, duration=duration)
    (native_result, native_controller), (python_result, python_controller) = (
        runs["native"],
        runs["python"],
    )
    assert_same_run(native_result, python_result, f"{name} on {scenario_name}")
    # The controller object ends in the state the Python loop leaves it in.
    for (key, value), (other_key, other) in zip(
        native_controller.adapted_gains().items(), python_controller.adapted_gains().items()
    ):
        assert key == other_key
        np.testing.assert_allclose(value, other, rtol=RTOL, err_msg=f"{name}: final {key}")


@pytest.mark.parametrize("robot_name", ["ur5", "panda"])
@pytest.mark.parametrize("name", ["pdg", "smc", "nnsmc", "slotine_li"])
def test_native_equals_python_on_example_robot_data_arms(robot_name, name):
    pytest.importorskip("example_robot_data")
    runs = both_engines(load_scenario(f"{robot_name}-sim"), name, duration=1.0)
    assert_same_run(runs["native"][0], runs["python"][0], f"{name} on {robot_name}-sim")


@pytest.fixture(scope="module")
def user_scenario(tmp_path_factory) -> Path:
    """A scenario of a user's: its own reference, an early two-step payload, friction, logging."""
    path = tmp_path_factory.mktemp("scenario") / "mine.toml"
    path.write_text(
        """
name = "mine"
mode = "continuous"
duration = 1.2
dt = 0.002
log_period = 0.004
[integrator]
method = "dp45"
rtol = 1e-8
atol = 1e-9
[reference]
offset_deg = [10.0, 30.0, 60.0]
amplitude_deg = [20.0, 15.0, 25.0]
period = [1.5, 2.0, 2.5]
phase_deg = [0.0, 45.0, -30.0]
[payload]
times = [0.0, 0.31, 0.75]
masses = [0.0, 1.5, 3.0]
[friction]
viscous = [0.01, 0.05, 0.05]
coulomb = [0.01, 0.05, 0.05]
""",
        encoding="utf-8",
    )
    return path


@pytest.mark.parametrize("name", ["pd", "smc", "nnsmc", "asmc", "slotine_li", "nnsmc_auto"])
def test_native_equals_python_on_a_user_scenario(user_scenario, name):
    scenario = load_scenario(user_scenario)
    runs = both_engines(scenario, name)
    native_result, python_result = runs["native"][0], runs["python"][0]
    assert_same_run(native_result, python_result, f"{name} on a user scenario")
    assert set(native_result.payload_mass) == {0.0, 1.5, 3.0}


def test_native_equals_python_with_fixed_step_rk4_and_frozen_weights():
    # paper-exp's trajectory (45) keeps M_11 >= 0.05 kg m^2, so a fixed RK4 step is stable there.
    scenario = load_scenario("paper-exp")
    for freeze in (False, True):
        runs = {}
        for engine in ("native", "python"):
            integrator = FixedStepRK4(2.5e-4)
            controller = make_controller(
                "nnsmc", load_robot(), scenario.dt, **controller_options(scenario, "nnsmc")
            )
            result = simulate(
                scenario,
                controller,
                mode="continuous",
                duration=1.0,
                integrator=integrator,
                freeze_adaptation=freeze,
                engine=engine,
            )
            runs[engine] = (result, integrator.stats)
        assert_same_run(runs["native"][0], runs["python"][0], f"rk4, frozen={freeze}")
        assert_same_stats(runs["native"][1], runs["python"][1])
        k1 = runs["native"][0].gains["k1"]
        assert np.all(k1 == k1[0]) == freeze


def test_dormand_prince_takes_the_same_steps():
    scenario = load_scenario("paper-sim")
    stats = {}
    for engine in ("native", "python"):
        integrator = DormandPrince45()
        simulate(
            scenario,
            make_controller("smc", load_robot(), scenario.dt),
            duration=1.0,
            integrator=integrator,
            engine=engine,
        )
        stats[engine] = integrator.stats
    assert_same_stats(stats["native"], stats["python"])
    assert stats["native"].rejected > 0  # the near-vertical window exercises the error control


def test_measurement_model_noise_and_filter_match_over_the_run():
    scenario = load_scenario("paper-exp")
    unquantized = MeasurementModel(
        counts_per_rev=None, position_noise=2e-5, velocity_noise=1e-3, velocity_cutoff=80.0, seed=7
    )
    runs = both_engines(scenario, "nnsmc", measurement=unquantized, duration=4.0)
    assert_same_run(runs["native"][0], runs["python"][0], "noise and filter")
    encoders = MeasurementModel(position_noise=1e-5, velocity_cutoff=100.0, seed=1)
    runs = both_engines(scenario, "smc", measurement=encoders, duration=1.0)
    assert_same_run(runs["native"][0], runs["python"][0], "quantized encoders")
    q_read = runs["native"][0].q_measured
    counts = q_read / encoders.resolution
    assert np.max(np.abs(counts - np.round(counts))) > 1e-3  # the noise is there


def test_divergence_is_reported_identically():
    # A 1 kHz sampled SMC on paper-sim diverges in joint 1 within 10 ms (the simulator docstring).
    scenario = load_scenario("paper-sim")
    errors = {}
    for engine in ("native", "python"):
        controller = make_controller("smc", load_robot(), scenario.dt)
        with pytest.raises(SimulationDivergedError) as caught:
            simulate(scenario, controller, mode="sampled", duration=1.0, engine=engine)
        errors[engine] = caught.value
    native_error, python_error = errors["native"], errors["python"]
    assert str(native_error) == str(python_error)
    assert (native_error.time, native_error.joint, native_error.signal) == (
        python_error.time,
        python_error.joint,
        python_error.signal,
    )
    assert native_error.joint == 0 and native_error.time < 0.02


def test_step_size_failure_is_reported_identically():
    scenario = load_scenario("paper-sim")
    messages = {}
    for engine in ("native", "python"):
        integrator = DormandPrince45(min_step=2e-4)  # the vertical pose needs 1.4e-4 s
        controller = make_controller("nnsmc", load_robot(), scenario.dt)
        with pytest.raises(SimulationDivergedError, match="Dormand-Prince") as caught:
            simulate(scenario, controller, duration=1.0, integrator=integrator, engine=engine)
        messages[engine] = (str(caught.value), caught.value.time, caught.value.joint)
    assert messages["native"] == messages["python"]


class UserSMC(SlidingModeController):
    """A user's controller: Python code, which only the Python engine can run."""

    def torque(self, t, q, v, ref):
        return super().torque(t, q, v, ref) * 1.0


def test_auto_falls_back_to_python_and_native_refuses_with_the_reason():
    scenario = load_scenario("paper-exp")
    robot = load_robot()
    spec = controller_run(scenario, "smc", robot, duration=0.2)
    assert choose_engine(spec, "auto") == "native"
    user = UserSMC(robot, scenario.dt)
    user_run = simulate(scenario, user, duration=0.2)  # auto: the Python loop
    reference = simulate(scenario, make_controller("smc", robot, scenario.dt), duration=0.2)
    np.testing.assert_allclose(user_run.q, reference.q, atol=ATOL)
    with pytest.raises(ConfigurationError, match="UserSMC is not a built-in controller"):
        simulate(scenario, user, duration=0.2, engine="native")
    with pytest.raises(ConfigurationError, match="engine must be one of"):
        execute(spec, "fast")


def test_batch_on_two_threads_equals_runs_alone_and_isolates_a_divergence():
    scenario = load_scenario("paper-exp")
    robot = load_robot()
    names = ["pd", "nnsmc", "slotine_li", "asmc", "nnsmc_fd"]
    alone = [execute(controller_run(scenario, name, robot, duration=1.0), "native") for name in names]
    specs = [controller_run(scenario, name, robot, duration=1.0) for name in names]
    hot = make_controller("smc", robot, scenario.dt, robust_gain=2000.0)
    specs.insert(2, replace(controller_run(scenario, "smc", robot, duration=1.0), controller=hot))
    outcomes = execute_many(specs, "native", threads=2)
    assert isinstance(outcomes[2], SimulationDivergedError)
    for name, expected, outcome in zip(names, alone, outcomes[:2] + outcomes[3:]):
        assert_same_run(outcome, expected, f"{name} in a batch")
        np.testing.assert_array_equal(outcome.q, expected.q, err_msg=f"{name}: bitwise")


def test_a_controller_shared_between_runs_is_refused():
    scenario = load_scenario("paper-exp")
    spec = controller_run(scenario, "nnsmc", load_robot(), duration=0.1)
    with pytest.raises(ConfigurationError, match="its own controller"):
        native.run_many([spec, spec])


def test_floor_checks_its_arguments():
    robot = load_robot()
    native.floor(robot, robot, 1000)
    with pytest.raises(ConfigurationError, match="evaluations"):
        native.floor(robot, robot, -1)
    pytest.importorskip("example_robot_data")
    with pytest.raises(ConfigurationError, match="one size"):
        native.floor(robot, load_robot("ur5"), 10)


class UserPlant(Plant):
    """A plant of a user's: other physics, which only the Python engine runs."""

    def accel(self, level, q, v, tau, sign=None):
        return super().accel(level, q, v, 0.9 * tau, sign)


def test_a_plant_of_a_users_runs_on_python_and_native_refuses_it():
    scenario = load_scenario("paper-exp")
    robot = load_robot()
    friction = JointFriction(scenario.viscous_friction, scenario.coulomb_friction)
    plant = UserPlant(robot, scenario.payload, friction)
    controller = make_controller("smc", robot, scenario.dt)
    with pytest.raises(ConfigurationError, match="UserPlant is not the built-in Plant"):
        simulate(scenario, controller, plant=plant, duration=0.1, engine="native")
    weak = simulate(scenario, controller, plant=plant, duration=0.3)  # auto: the Python loop
    strong = simulate(scenario, controller, duration=0.3)
    assert np.max(np.abs(weak.q - strong.q)) > 1e-6


@pytest.mark.parametrize("name", ["nnsmc", "nnsmc_fd", "nnsmc_auto", "asmc", "slotine_li"])
def test_adapting_runs_continued_without_reset_match(name):
    """Two chained runs, the second from the state the first left (reset=False, q0, v0)."""
    scenario = load_scenario("paper-exp")
    robot = load_robot()
    finals = {}
    for engine in ("native", "python"):
        controller = make_controller(name, robot, scenario.dt, **controller_options(scenario, name))
        q0 = scenario.reference(0.0).q + 0.02  # an initial error, so that every law adapts
        first = simulate(scenario, controller, duration=0.5, q0=q0, engine=engine)
        second = simulate(
            scenario,
            controller,
            duration=0.5,
            reset=False,
            q0=first.q[-1],
            v0=first.v[-1],
            engine=engine,
        )
        finals[engine] = (first, second, controller.adapted_gains())
    for part in (0, 1):
        assert_same_run(finals["native"][part], finals["python"][part], f"{name}, run {part + 1}")
    gains = finals["native"][1].gains
    assert any(np.any(values != values[0]) for values in gains.values()), "nothing adapted"
    for key, value in finals["python"][2].items():
        np.testing.assert_allclose(finals["native"][2][key], value, rtol=RTOL, err_msg=key)


@pytest.mark.parametrize("name", ["smc", "nnsmc", "slotine_li"])
def test_rosenbrock_native_equals_python(name, user_scenario):
    for scenario, duration in ((load_scenario("paper-sim"), 2.0), (load_scenario(user_scenario), None)):
        runs = {}
        for engine in ("native", "python"):
            integrator = Rosenbrock2()
            robot = load_robot(scenario.robot)
            controller = make_controller(name, robot, scenario.dt, **controller_options(scenario, name))
            result = simulate(
                scenario, controller, duration=duration, integrator=integrator, engine=engine
            )
            runs[engine] = (result, integrator.stats)
        assert_same_run(runs["native"][0], runs["python"][0], f"ros2, {name} on {scenario.name}")
        assert_same_stats(runs["native"][1], runs["python"][1])


@pytest.mark.parametrize("scenario_name, duration", CASES)
@pytest.mark.parametrize("name", ["nnsmc", "nnsmc_fd", "nnsmc_auto"])
def test_full_gradient_native_equals_python(scenario_name, duration, name):
    """The full-gradient option (slopes also through the feed-forward) in both engines.

    Starts 0.02 rad off the reference so that the slopes leave their dead zone at once; the test
    checks that they move, and moved differently from the network-only law.
    """
    scenario = load_scenario(scenario_name)
    robot = load_robot(scenario.robot)
    q0 = scenario.reference(0.0).q + 0.02
    results = {}
    for engine, path in (("native", "full"), ("python", "full"), ("native", "network")):
        options = controller_options(scenario, name) | {"gradient_path": path}
        controller = make_controller(name, robot, scenario.dt, **options)
        results[engine, path] = simulate(scenario, controller, duration=duration, q0=q0, engine=engine)
    full = results["native", "full"]
    assert_same_run(full, results["python", "full"], f"{name} (full gradient) on {scenario_name}")
    for slope in ("lambda1", "lambda2"):
        assert np.any(full.gains[slope] != full.gains[slope][0]), f"{slope} never adapted"
    assert not np.array_equal(full.gains["lambda2"], results["native", "network"].gains["lambda2"])
