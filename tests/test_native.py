"""The compiled kernel against the Python loop, which is its specification.

Tolerances. Both engines do the same floating-point operations in the same order, except for the
rigid-body terms, which the native engine takes by default from the model's generated dynamics
(Pinocchio's algorithms generated as C, equal to the library's calls to about 1e-16 relative,
tests/test_generated_dynamics.py) and the Python engine from the Pinocchio library, and a few
reductions (the Dormand-Prince stage sums, ``Y theta``) whose summation order differs (the laws
take ``tanh`` from the C library, as the kernel: ``controllers.base.libm_tanh``); runs then agree
to about 1e-12 over the windows compared here with Dormand-Prince, to about 1e-9 with ROS2, whose
linear solves near the vertical pose amplify such differences. Over the whole 40 s of paper-sim the
generated dynamics part PD+G and SMC by up to 1e-5 rad, their runs' own sensitivity to rounding;
``tests/test_engine_agreement.py`` holds every law but super-twisting there with Pinocchio's calls.
We assert 1e-9 on positions [rad] and velocities [rad/s], 1e-9 of the run's peak torque on torques
(1e-10 relative: peaks reach 60 N m), and 1e-9 relative on the logged weights. With encoder
quantization a 1e-16 difference can move a reading across a count boundary, after which
the runs differ by one count (3e-4 rad), so the quantized case is compared over a short window
(and the unquantized noise and filter over a long one).

Runs that amplify rounding are compared with ``dynamics="pinocchio"`` (the same arithmetic as the
Python loop) to 1e-9, and with the generated dynamics within their own sensitivity to a 1e-15 rad
change of the start (:func:`assert_equal_up_to_rounding_sensitivity`): the super-twisting law at
``s = 0``, and the finite-difference sensitivity estimator of ``nnsmc_fd`` and ``nnsmc_auto``, whose
ratio ``dq dtau / (dtau^2 + eps^2)`` of differences of nearly equal numbers carries a 1e-16 change of
the plant's acceleration into its adaptation (:data:`AMPLIFY_ROUNDING`).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from nnsmc_pin import SplineReference, load_reference_table, load_robot, load_scenario
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.controllers.registry import CONTROLLERS, make_controller
from nnsmc_pin.controllers.sensitivity import FiniteDifferenceSensitivity
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError
from nnsmc_pin.model.nominal import NominalModel
from nnsmc_pin.plant.dormand_prince import RESTARTS, DormandPrince45
from nnsmc_pin.plant.friction import JointFriction
from nnsmc_pin.plant.integrators import FixedStepRK4
from nnsmc_pin.plant.measurement import MeasurementModel
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.plant.plant import Plant
from nnsmc_pin.plant.rosenbrock import Rosenbrock2
from nnsmc_pin.simulation import native
from nnsmc_pin.simulation.resolved_run import build_plant
from nnsmc_pin.simulation.simulator import choose_engine, execute, execute_many, simulate
from nnsmc_pin.studies.experiment import controller_options, controller_run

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
    for signal in ("q", "v", "tau", "tau_cmd", "q_ref", "payload_mass"):
        np.testing.assert_allclose(
            getattr(native_result, signal),
            getattr(python_result, signal),
            rtol=0.0,
            atol=ATOL * (torque_scale if signal.startswith("tau") else 1.0),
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
    counts = ("accepted", "rejected", "evaluations", "restarts")
    assert [getattr(native_stats, c) for c in counts] == [getattr(python_stats, c) for c in counts]
    for bound in ("smallest_step", "largest_step"):
        np.testing.assert_allclose(
            getattr(native_stats, bound),
            getattr(python_stats, bound),
            rtol=1e-6,
            err_msg=f"integrator {bound}: native vs Python",
        )


CASES = [
    ("paper-sim", 2.0),  # continuous, Dormand-Prince, through the near-vertical window at t = 0
    ("paper-exp", 3.0),  # sampled at 1 kHz, RK4 substeps
]


AMPLIFY_ROUNDING = ("nnsmc_fd", "nnsmc_auto")
"""Controllers with the finite-difference sensitivity estimator, see the module docstring."""


def same_arithmetic(name: str) -> str | None:
    """The native engine's dynamics for an exact comparison of ``name`` with the Python loop."""
    return "pinocchio" if name in AMPLIFY_ROUNDING else None


ROUNDING_SENSITIVE = {("super_twisting", "paper-sim")}
"""Runs that their specification determines only up to their sensitivity to rounding: the
super-twisting term ``|s|^(1/2)`` is not Lipschitz at ``s = 0``, where paper-sim starts, on joint 1
near the vertical (``m11 = 5.5e-4 kg m^2``) and under Dormand-Prince's step control. A 1e-15 rad
change of ``q0`` moves the Python run by about 5e-7 rad, so 1e-9 cannot be asked of two engines
whose reference and step-size arithmetic agree to an ulp, not bitwise. Such a case is checked by
:func:`assert_equal_up_to_rounding_sensitivity` instead."""


def assert_equal_up_to_rounding_sensitivity(scenario, name, duration):
    """Bitwise equal on a fixed step; with the adaptive step, within the run's own sensitivity.

    Over the first tenth of ``duration``: the sensitivity shows within milliseconds, and the
    Python engine needs small steps through the non-Lipschitz law.
    """
    duration = 0.1 * duration
    robot = load_robot(scenario.robot)

    def run(engine, integrator=None, shift=0.0, dynamics=None):
        controller = make_controller(name, robot, scenario.dt, **controller_options(scenario, name))
        q0 = scenario.reference(0.0).q + np.array([shift] + [0.0] * (robot.nv - 1))
        plant = build_plant(scenario, robot)
        return simulate(
            scenario,
            controller,
            plant=plant,
            engine=engine,
            duration=duration,
            q0=q0,
            integrator=integrator,
            dynamics=dynamics,
        )

    # bitwise needs the same arithmetic: Pinocchio's calls in both engines
    fixed = {
        engine: run(engine, FixedStepRK4(2.5e-4), dynamics="pinocchio")
        for engine in ("native", "python")
    }
    for signal in ("q", "v", "tau"):
        np.testing.assert_array_equal(
            getattr(fixed["native"], signal),
            getattr(fixed["python"], signal),
            err_msg=f"{name} on {scenario.name}, fixed-step RK4: {signal}",
        )
    native_run, python_run, shifted = run("native"), run("python"), run("python", shift=1e-15)
    sensitivity = np.max(np.abs(shifted.q - python_run.q))
    assert sensitivity > 1e-8, f"{name} on {scenario.name} is no longer sensitive: remove the case"
    difference = np.max(np.abs(native_run.q - python_run.q))
    print(
        f"{name} on {scenario.name}: native - Python {difference:.3g} rad, q0 + 1e-15 {sensitivity:.3g}"
    )
    assert difference <= 10.0 * sensitivity, (difference, sensitivity)


@pytest.mark.parametrize("scenario_name, duration", CASES)
@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_native_equals_python_for_every_controller(scenario_name, duration, name):
    scenario = load_scenario(scenario_name)
    if (name, scenario_name) in ROUNDING_SENSITIVE:
        assert_equal_up_to_rounding_sensitivity(scenario, name, duration)
        return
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


def _scenario_data(base, **changes):
    """A bundled scenario with issue 9's data: payload ramps and rigid payloads, model error and
    actuator limits."""
    return replace(load_scenario(base), **changes)


DATA_CASES = {
    "ramp, offset, inertia": dict(
        payload=PayloadSchedule(
            np.array([0.0, 0.5, 1.5]),
            np.array([0.0, 0.5, 2.0]),
            "linear",
            offset=np.array([0.03, -0.02, 0.05]),
            inertia=np.diag([0.01, 0.02, 0.015]),
        )
    ),
    "nominal error": dict(nominal=NominalModel(np.array([0.7, 0.8, 1.2]), np.array(0.95), 0.5)),
    "torque limits": dict(torque_limit=np.array([500.0, 43.5, 9.9])),
}


@pytest.mark.parametrize("case", list(DATA_CASES))
@pytest.mark.parametrize("scenario_name, duration", [("paper-exp", 2.5), ("paper-sim", 1.5)])
@pytest.mark.parametrize("name", ["smc", "nnsmc"])
def test_native_equals_python_on_scenario_data(case, scenario_name, duration, name):
    scenario = _scenario_data(scenario_name, **DATA_CASES[case])
    specs = [controller_run(scenario, name, duration=duration) for _ in range(2)]
    assert native.unsupported(specs[0]) is None
    native_result, python_result = execute(specs[0], "native"), execute(specs[1], "python")
    assert_same_run(native_result, python_result, f"{name} on {scenario_name} with {case}")
    if case == "torque limits" and scenario_name == "paper-exp":
        assert python_result.saturation.max() > 0.0, "the limits act"


@pytest.mark.parametrize("method", ["dp45", "ros2"])
def test_native_equals_python_with_a_ramp_and_limits_in_continuous_mode(method):
    scenario = _scenario_data(
        "paper-sim",
        **DATA_CASES["ramp, offset, inertia"],
        torque_limit=np.array([500.0, 38.5, 500.0]),  # 90 % of the peak command
        integrator={"method": method},
    )
    specs = [controller_run(scenario, "nnsmc", duration=2.0) for _ in range(2)]
    native_result, python_result = execute(specs[0], "native"), execute(specs[1], "python")
    assert_same_run(native_result, python_result, f"ramp and limits with {method}")
    assert_same_stats(specs[0].integrator.stats, specs[1].integrator.stats)


def test_native_equals_python_with_a_rate_limit():
    scenario = _scenario_data("paper-exp", rate_limit=np.array([1000.0, 1000.0, 1000.0]))
    specs = [controller_run(scenario, "nnsmc", duration=2.0) for _ in range(2)]
    native_result, python_result = execute(specs[0], "native"), execute(specs[1], "python")
    assert_same_run(native_result, python_result, "rate limit")
    assert python_result.saturation.max() > 0.0, "the rate limit acts"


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


def both_engines_run(scenario, name, engine, **kwargs):
    """One run of ``name`` on ``scenario`` with ``engine`` and a fresh controller."""
    robot = load_robot(scenario.robot)
    controller = make_controller(name, robot, scenario.dt, **controller_options(scenario, name))
    return simulate(scenario, controller, plant=build_plant(scenario, robot), engine=engine, **kwargs)


@pytest.mark.parametrize("restart", RESTARTS)
@pytest.mark.parametrize("name", ["pd", "pdg", "smc", "nnsmc", "asmc"])
def test_native_equals_python_in_either_restart_mode(restart, name):
    """Both engines, either restart rule, through paper-sim's near-vertical window and a payload
    step at 0.75 s: the same floats (to 1e-9, as every case here) and the same steps, restarts
    included, so the kernel's loop restarts where the Python loop does."""
    scenario = replace(
        load_scenario("paper-sim"),
        payload=PayloadSchedule(np.array([0.0, 0.75]), np.array([0.0, 2.0])),
    )
    runs = {}
    for engine in ("native", "python"):
        integrator = DormandPrince45(restart=restart)
        runs[engine] = (
            both_engines_run(scenario, name, engine, duration=1.5, integrator=integrator),
            integrator.stats,
        )
    assert_same_run(runs["native"][0], runs["python"][0], f"{name}, restart={restart}")
    assert_same_stats(runs["native"][1], runs["python"][1])


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_restarts_follow_each_controllers_declaration_in_both_engines(name):
    """With ``restart="at_jumps"`` DP45 restarts at every instant for a controller that declares
    that its torque jumps there (Python's ``torque_jumps``, the kernel's ``torque_jumps()``), and
    otherwise only at the start and at the payload step; frozen, no controller jumps. Continuous
    paper-exp (M_11 >= 0.05 kg m^2, so cheap steps), payload step at 0.1 s, 0.3 s: 300 periods."""
    scenario = replace(
        load_scenario("paper-exp"),
        mode="continuous",
        payload=PayloadSchedule(np.array([0.0, 0.1]), np.array([0.0, 1.0])),
    )
    for freeze in (False, True):
        restarts = {}
        for engine in ("native", "python"):
            integrator = DormandPrince45(restart="at_jumps")
            both_engines_run(
                scenario,
                name,
                engine,
                duration=0.3,
                integrator=integrator,
                freeze_adaptation=freeze,
            )
            restarts[engine] = integrator.stats.restarts
        jumps = make_controller(name, load_robot(), scenario.dt).torque_jumps
        expected = 300 if jumps and not freeze else 2
        assert restarts == {"native": expected, "python": expected}, (name, freeze, jumps)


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
    np.testing.assert_allclose(
        user_run.q,
        reference.q,
        atol=ATOL,
        err_msg="user SMC subclass on the Python loop against the built-in SMC: q",
    )
    with pytest.raises(ConfigurationError, match="UserSMC is not a built-in controller"):
        simulate(scenario, user, duration=0.2, engine="native")
    with pytest.raises(ConfigurationError, match="engine must be one of"):
        execute(spec, "fast")


class UserNNSMC(NeuralSlidingModeController):
    """A user's NNSMC: Python code that the kernel cannot know."""


def test_native_runs_the_nnsmc_by_its_composition_and_refuses_a_subclass():
    """The kernel's NNSMC follows the law and sensitivity it is composed with, whatever built it;
    a subclass is refused with the reason (and runs on the Python loop)."""
    scenario = load_scenario("paper-exp")
    robot = load_robot()
    composed = NeuralSlidingModeController(
        robot,
        scenario.dt,
        sensitivity=FiniteDifferenceSensitivity(robot.nv),
        learning_rates=make_controller("nnsmc_fd", robot, scenario.dt).adaptation.learning_rates,
    )
    q0 = scenario.reference(0.0).q + 0.02
    by_hand = simulate(scenario, composed, duration=0.5, q0=q0, engine="native")
    registered = make_controller("nnsmc_fd", robot, scenario.dt)
    by_name = simulate(scenario, registered, duration=0.5, q0=q0, engine="python")
    assert_same_run(by_hand, by_name, "NNSMC + FiniteDifferenceSensitivity against nnsmc_fd")
    assert (by_hand.controller, by_name.controller) == ("nnsmc", "nnsmc_fd")
    user = UserNNSMC(robot, scenario.dt)
    with pytest.raises(
        ConfigurationError,
        match="UserNNSMC is not a built-in controller: it subclasses NeuralSlidingModeController",
    ):
        simulate(scenario, user, duration=0.1, engine="native")
    assert choose_engine(controller_run(scenario, "nnsmc", robot, duration=0.1), "auto") == "native"


@pytest.mark.parametrize("name", ["nnsmc", "nnsmc_fd", "nnsmc_auto"])
def test_offset_input_is_the_networks_in_both_engines(name):
    """K_o of eq. (21), a parameter of the controller's network, reaches the kernel's torque and
    its adaptation step (eq. 37) as it does the Python loop's; 1.7 changes the run, so the check
    has teeth."""
    scenario = load_scenario("paper-exp")
    robot = load_robot()
    q0 = scenario.reference(0.0).q + 0.02
    results = {}
    for engine, offset_input in (("native", 1.7), ("python", 1.7), ("native", 1.0)):
        options = controller_options(scenario, name) | {"offset_input": offset_input}
        controller = make_controller(name, robot, scenario.dt, **options)
        results[engine, offset_input] = simulate(
            scenario, controller, duration=1.0, q0=q0, engine=engine, dynamics=same_arithmetic(name)
        )
    assert_same_run(results["native", 1.7], results["python", 1.7], f"{name} with K_o = 1.7")
    assert results["native", 1.7].controller == name
    assert not np.array_equal(results["native", 1.7].tau, results["native", 1.0].tau), "K_o unused"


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

    def accel(self, q, v, tau, sign=None):
        return super().accel(q, v, 0.9 * tau, sign)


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


ADAPTING = [name for name in CONTROLLERS if make_controller(name, load_robot(), 1e-3).adapted_gains()]
"""The registered controllers with adapted state (every one but the fixed-gain laws)."""


@pytest.mark.parametrize("name", ADAPTING)
def test_adapting_runs_continued_without_reset_match(name):
    """Two chained runs, the second from the state the first left (reset=False, q0, v0)."""
    scenario = load_scenario("paper-exp")
    robot = load_robot()
    finals = {}
    for engine in ("native", "python"):
        controller = make_controller(name, robot, scenario.dt, **controller_options(scenario, name))
        q0 = scenario.reference(0.0).q + 0.02  # an initial error, so that every law adapts
        dynamics = same_arithmetic(name)
        first = simulate(scenario, controller, duration=0.5, q0=q0, engine=engine, dynamics=dynamics)
        second = simulate(
            scenario,
            controller,
            duration=0.5,
            reset=False,
            q0=first.q[-1],
            v0=first.v[-1],
            engine=engine,
            dynamics=dynamics,
        )
        finals[engine] = (first, second, controller.adapted_gains())
    for part in (0, 1):
        assert_same_run(finals["native"][part], finals["python"][part], f"{name}, run {part + 1}")
    gains = finals["native"][1].gains
    assert any(np.any(values != values[0]) for values in gains.values()), "nothing adapted"
    for key, value in finals["python"][2].items():
        np.testing.assert_allclose(
            finals["native"][2][key], value, rtol=RTOL, err_msg=f"{name}: final {key}, native vs Python"
        )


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


# ---------------------------------------------------------------------------------------------
# Spline references (waypoints and tables) on both engines.

SPLINE_DURATION = 3.0


def waypoint_reference() -> SplineReference:
    """A brisk waypoint motion (peaks near 2 rad/s on joint 1) that keeps the arm well away from
    the vertical pose of paper-sim's t = 0 (q2 >= 20 deg, q3 >= 30 deg): M11 stays large, so the
    1 kHz sampled loop of paper-exp is stable on it."""
    return SplineReference.from_waypoints_deg(
        [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0],
        [
            [0.0, 30.0, 50.0],
            [35.0, 45.0, 30.0],
            [-25.0, 20.0, 75.0],
            [20.0, 50.0, 40.0],
            [-10.0, 25.0, 70.0],
            [30.0, 40.0, 45.0],
            [0.0, 35.0, 60.0],
        ],
    )


@pytest.fixture(scope="module")
def table_reference(tmp_path_factory) -> SplineReference:
    """A logged task: positions, velocities and accelerations every 20 ms, as a .npz file."""
    t = np.linspace(0.0, SPLINE_DURATION, 151)
    offset, amplitude = np.deg2rad([10.0, 35.0, 55.0]), np.deg2rad([30.0, 12.0, 20.0])
    omega, phase = np.array([2.5, 4.0, 3.0]), np.array([0.0, 1.0, -0.5])
    angle = np.outer(t, omega) + phase
    path = tmp_path_factory.mktemp("table") / "task.npz"
    np.savez(
        path,
        t=t,
        q_d=offset + amplitude * np.sin(angle),
        v_d=amplitude * omega * np.cos(angle),
        a_d=-amplitude * omega**2 * np.sin(angle),
    )
    return load_reference_table(path, dof=3)


@pytest.mark.parametrize("kind", ["waypoints", "table"])
def test_kernel_samples_spline_references_as_python_does(kind, table_reference, rng):
    reference = waypoint_reference() if kind == "waypoints" else table_reference
    # Random times, every break exactly (the interval rule), and times beyond both ends.
    times = np.concatenate(
        [rng.uniform(reference.start - 0.2, reference.end + 0.2, 2000), reference.breaks]
    )
    expected = reference.table(times)
    sampled = native._core.reference_table(native.native_reference(reference), times)
    for i, field in enumerate(("q", "v", "a")):
        # The same operations in the same order, without fused multiply-add: the same floats.
        np.testing.assert_array_equal(sampled[i], expected[i], err_msg=f"{kind}: {field}")


def test_kernel_samples_a_padded_linear_spline_as_python_does():
    reference = SplineReference(np.array([0.0, 1.0, 3.0]), np.array([[[2.0], [0.5]], [[-1.0], [2.5]]]))
    assert reference.degree == 2
    times = np.linspace(-1.0, 4.0, 101)
    expected = reference.table(times)
    sampled = native._core.reference_table(native.native_reference(reference), times)
    for i in range(3):
        np.testing.assert_array_equal(sampled[i], expected[i], err_msg=f"field {i}")
    np.testing.assert_array_equal(expected[2], 0.0, err_msg="a linear spline has no acceleration")


@pytest.mark.parametrize("kind", ["waypoints", "table"])
@pytest.mark.parametrize("scenario_name", ["paper-exp", "paper-sim"])  # sampled RK4; continuous DP45
@pytest.mark.parametrize("name", ["smc", "nnsmc"])
def test_native_equals_python_on_spline_references(kind, scenario_name, name, table_reference):
    reference = waypoint_reference() if kind == "waypoints" else table_reference
    scenario = replace(load_scenario(scenario_name), reference=reference)
    runs = both_engines(scenario, name, duration=SPLINE_DURATION)
    native_result, python_result = runs["native"][0], runs["python"][0]
    label = f"{name} on {scenario_name} with a {kind} reference"
    assert_same_run(native_result, python_result, label)
    # The runs are the tracking task they claim to be: the reference moves briskly, M11 stays
    # far from the vertical pose's 5.5e-4 kg m^2, and the arm follows within a few degrees.
    robot = load_robot()
    q_ref = native_result.q_ref
    assert np.max(np.abs(np.diff(q_ref, axis=0))) / scenario.dt > 1.0, label
    assert min(robot.mass_matrix(q)[0, 0] for q in q_ref[::50]) > 0.05, label
    assert np.max(np.abs(native_result.q - q_ref)) < np.deg2rad(5.0), label


def test_restarts_at_the_breaks_of_a_spline_reference_in_both_engines():
    """A spline's third derivative jumps at its breaks; a Dormand-Prince step across one loses its
    order, and its error control then made the run sensitive to rounding (a 1e-15 rad change of
    q0 moved it by 6e-9 rad/s): DP45 restarts at the breaks that are control instants, here
    0.5, 1.0, ..., 2.5 s of the 3 s waypoint motion, besides t = 0."""
    scenario = replace(load_scenario("paper-sim"), reference=waypoint_reference())
    restarts = {}
    for engine in ("native", "python"):
        integrator = DormandPrince45(restart="at_jumps")
        both_engines_run(scenario, "smc", engine, duration=SPLINE_DURATION, integrator=integrator)
        restarts[engine] = integrator.stats.restarts
    assert restarts == {"native": 6, "python": 6}


class UserReference(SplineReference):
    """A user's reference: its sampling may differ, so only the Python engine runs it."""


def test_native_refuses_an_unknown_reference_with_the_reason():
    scenario = load_scenario("paper-exp")
    spline = waypoint_reference()
    user = UserReference(np.array(spline.breaks), np.array(spline.coefficients))
    spec = controller_run(replace(scenario, reference=user), "smc", load_robot(), duration=0.2)
    assert "UserReference is not built in" in native.unsupported(spec)
    assert choose_engine(spec, "auto") == "python"
    spline_spec = controller_run(replace(scenario, reference=spline), "smc", load_robot(), duration=0.2)
    assert native.unsupported(spline_spec) is None
    with pytest.raises(ConfigurationError, match="cannot sample a UserReference"):
        native.native_reference(user)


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
        results[engine, path] = simulate(
            scenario, controller, duration=duration, q0=q0, engine=engine, dynamics=same_arithmetic(name)
        )
    full = results["native", "full"]
    assert_same_run(full, results["python", "full"], f"{name} (full gradient) on {scenario_name}")
    for slope in ("lambda1", "lambda2"):
        assert np.any(full.gains[slope] != full.gains[slope][0]), f"{slope} never adapted"
    assert not np.array_equal(full.gains["lambda2"], results["native", "network"].gains["lambda2"])


@pytest.mark.parametrize("name", AMPLIFY_ROUNDING)
def test_generated_dynamics_agree_within_the_finite_difference_estimators_sensitivity(name):
    """nnsmc_fd and nnsmc_auto with the generated dynamics: as close to the Python loop as the
    Python loop is to itself from a start 1e-15 rad away (full gradient, paper-exp, 3 s: the case
    that amplifies rounding most)."""
    scenario = load_scenario("paper-exp")
    robot = load_robot()

    def run(engine, shift=0.0):
        options = controller_options(scenario, name) | {"gradient_path": "full"}
        controller = make_controller(name, robot, scenario.dt, **options)
        q0 = scenario.reference(0.0).q + 0.02 + np.array([shift, 0.0, 0.0])
        return simulate(scenario, controller, duration=3.0, q0=q0, engine=engine)

    python_run, shifted, generated = run("python"), run("python", 1e-15), run("native")
    assert generated.build["dynamics"] == "generated"
    sensitivity = float(np.max(np.abs(shifted.q - python_run.q)))
    difference = float(np.max(np.abs(generated.q - python_run.q)))
    print(f"{name}: generated - Python {difference:.3g} rad, q0 + 1e-15 {sensitivity:.3g}")
    assert sensitivity > 1e-8, "no longer rounding-sensitive: compare at 1e-9 instead"
    assert difference <= 10.0 * sensitivity, (difference, sensitivity)


def test_native_progress_moves_during_a_run_and_ends_at_one():
    scenario = load_scenario("paper-sim")
    robot = load_robot()
    seen: list[float] = []
    spec = controller_run(scenario, "super_twisting", robot, duration=20.0)  # about 1 s of work
    execute(spec, "native", seen.append)
    assert seen[-1] == 1.0
    assert any(0.0 < fraction < 1.0 for fraction in seen), seen
    assert all(b >= a for a, b in zip(seen, seen[1:])), "progress went back"


def test_an_interrupt_during_a_native_batch_cancels_its_runs(monkeypatch):
    """A KeyboardInterrupt while the kernel runs (here raised by the progress callback, as Ctrl-C
    raises it in the waiting thread) stops the kernel's runs at their next check and propagates."""
    trackers = []
    make = native._core.BatchProgress
    monkeypatch.setattr(native._core, "BatchProgress", lambda: trackers.append(make()) or trackers[-1])
    scenario = load_scenario("paper-sim")
    robot = load_robot()
    specs = [controller_run(scenario, "super_twisting", robot, duration=40.0) for _ in range(2)]

    def interrupt(fraction: float) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        execute_many(specs, "native", 2, interrupt)
    (tracker,) = trackers
    total = sum(spec.timing.steps for spec in specs)
    assert 0 < tracker.periods < total / 4, (tracker.periods, total)
