"""The hydraulic bench (issue 10): checks of the plant against physics that could fail."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pinocchio as pin
import pytest
from test_native import assert_same_run

from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import ConfigurationError, SchemaError, StepTooStiffError
from nnsmc_pin.model.cylinder import HydraulicCylinder
from nnsmc_pin.model.params import ManipulatorParams
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.plant.friction import JointFriction
from nnsmc_pin.plant.hydraulics import HydraulicPlant, load_hydraulic_parameters
from nnsmc_pin.plant.hydraulics.bandwidth import (
    bandwidth_3db,
    blocked_step_response,
    sine_response,
    torque_bandwidth,
)
from nnsmc_pin.plant.hydraulics.parameters import SupplyParameters
from nnsmc_pin.plant.hydraulics.servo_valve import ServoValve
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.resources import scenario_dir
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.native import unsupported
from nnsmc_pin.simulation.simulator import execute, execute_many, simulate
from nnsmc_pin.studies.experiment import controller_run
from nnsmc_pin.studies.scenario_edits import every_element_on

Q_MID = np.deg2rad([0.0, 20.0, 40.0])


@pytest.fixture(scope="module")
def robot():
    return load_robot("manipulator_3dof")


@pytest.fixture(scope="module")
def parameters():
    return load_hydraulic_parameters()


class _CentredValve:
    """An inner loop that always commands the valve to its centre."""

    def command(self, *args):
        return np.zeros(3)


def test_cylinder_kinematics_is_eq_3_4(parameters, robot):
    plant = HydraulicPlant(robot, parameters)
    cylinder = HydraulicCylinder.from_params(ManipulatorParams())
    for q3 in np.linspace(0.1, cylinder.q3_max - 0.1, 7):
        y, jacobian = plant.drives[2].kinematics(q3)
        np.testing.assert_allclose(
            [y, jacobian],
            [cylinder.position(q3), cylinder.jacobian(q3)],
            rtol=1e-12,
            err_msg=f"q3 = {q3}",
        )


def test_blocked_piston_pressure_rises_at_beta_over_v_times_flow(parameters, robot):
    plant = HydraulicPlant(robot, parameters)
    plant.reset(Q_MID, np.zeros(3))
    # 75 bar across the open edge: far above the laminar transition
    x = plant.with_pressures(plant.state, np.full(3, 3.0e6), np.full(3, 6.0e6))
    _, _, _, _, x_v, _, p_s = plant.split(x)
    x_v[:] = 0.4
    terms = plant.terms(x, np.zeros(3))
    np.testing.assert_allclose(
        terms.p_a, 3.0e6, rtol=1e-12, err_msg="p_a of the state just set"
    )  # the contents hold the pressures
    valve = parameters.valve
    k_v = valve.rated_flow / math.sqrt(valve.rated_pressure_drop)
    flow = k_v * 0.4 * math.sqrt(p_s[0] - 3.0e6)
    leak = np.array([a.leakage for a in parameters.actuators]) * (3.0e6 - 6.0e6)
    beta = plant.oil.bulk_modulus_at(np.array(3.0e6))
    expected = beta / terms.volume_a * (flow - leak) * plant.oil.specific_volume(np.array(3.0e6))
    rate_a, _ = plant.pressure_rates(x, np.zeros(3))
    # regularized sqrt: relative error (dp_tr / dp)^2 / 4 = 5e-5 at 75 bar
    np.testing.assert_allclose(rate_a, expected, rtol=1e-4, err_msg="p_a' != beta_e/V Q")
    # with 0.5 % air the oil is 3.9 % softer than the liquid at 30 bar (3.5 % air, 0.4 % liquid)
    assert 0.955 * parameters.fluid.bulk_modulus < beta < 0.965 * parameters.fluid.bulk_modulus


def test_centred_valve_holds_against_gravity_with_the_chamber_stiffness(parameters, robot):
    """Load 0.5 kg onto the arm with centred valves and no leakage: it settles where the oil
    springs ``beta (A_a^2/V_a + A_b^2/V_b) J^2`` (plus gravity's own stiffness) balance the load."""
    tight = dataclasses.replace(
        parameters,
        actuators=tuple(dataclasses.replace(a, leakage=0.0) for a in parameters.actuators),
    )
    damping = JointFriction(np.array([5.0, 200.0, 20.0]), np.zeros(3))
    plant = HydraulicPlant(robot, tight, PayloadSchedule([0.0], [0.5]), damping)
    plant.inner_loop = _CentredValve()
    plant.load_payload(0.0)
    gravity_before = pin.computeGeneralizedGravity(plant.model, plant._data, Q_MID).copy()
    plant.reset(Q_MID, np.zeros(3), gravity_before)
    plant.load_payload(0.5)
    gravity_after = pin.computeGeneralizedGravity(plant.model, plant._data, Q_MID).copy()
    dgdq = np.column_stack(
        [
            (
                pin.computeGeneralizedGravity(plant.model, plant._data, Q_MID + 1e-6 * e).copy()
                - pin.computeGeneralizedGravity(plant.model, plant._data, Q_MID - 1e-6 * e).copy()
            )
            / 2e-6
            for e in np.eye(3)
        ]
    )
    stiffness = np.diag(plant.chamber_stiffness(Q_MID))
    predicted = np.linalg.solve(stiffness + dgdq, gravity_before - gravity_after)
    q, v = Q_MID, np.zeros(3)
    for k in range(3000):
        q, v = plant.advance(k * 1e-3, q, v, 1e-3, 2)
    np.testing.assert_allclose(v, 0.0, atol=1e-6, err_msg="the arm has not settled")
    # linear prediction; the chambers' volume change over the deflection is < 1 %
    np.testing.assert_allclose(q - Q_MID, predicted, rtol=0.02, atol=1e-7, err_msg="deflection")
    assert np.abs(q[1] - Q_MID[1]) > 1e-4  # not vacuous: joint 2 moves 0.33 mrad


def _moving_plant(robot, parameters):
    plant = HydraulicPlant(robot, parameters)
    plant.reset(Q_MID, np.array([0.3, -0.2, 0.4]))
    return plant, plant.tau_ref + np.array([1.0, 8.0, -2.0])


def test_torque_loop_bandwidth_near_its_design(parameters, robot):
    plant = HydraulicPlant(robot, parameters)
    design = parameters.inner_loop.force_bandwidth
    for joint, step in ((0, 1.0), (1, 5.0), (2, 2.0)):
        measured = torque_bandwidth(plant, Q_MID, joint, step, duration=0.03, h=2e-5)
        # the spool's lag only slows the first-order design loop, by < 20 % at omega_v = 4 omega_f
        assert 0.8 * design < measured <= 1.05 * design, (joint, measured)


def test_torque_loop_frequency_response(parameters, robot):
    """Small sinusoids: the loop is linear there, passes the design 20 Hz above -3 dB (with more
    phase lag than the first-order design's -45 deg: the spool), and crosses -3 dB near 33 Hz.
    Measured (the bench's guide, held by tests/test_page_bench_guide.py): -3 dB at 32.3, 33.3,
    34.3 Hz; at 20 Hz gains 0.857-0.872, phase -56 to -57 deg."""
    plant = HydraulicPlant(robot, parameters)
    design = parameters.inner_loop.force_bandwidth
    small = sine_response(plant, Q_MID, 1, design, amplitude=0.02)
    large = sine_response(plant, Q_MID, 1, design, amplitude=0.2)
    assert abs(small - large) < 1e-3 * abs(large)  # small-signal: independent of the amplitude
    assert 1.0 / math.sqrt(2.0) < abs(large) < 1.0
    assert -90.0 < math.degrees(np.angle(large)) < -45.0
    bandwidth = bandwidth_3db(plant, Q_MID, 0, low=20.0, high=60.0, tolerance=0.1)
    assert 1.3 * design < bandwidth < 1.9 * design, bandwidth
    with pytest.raises(ConfigurationError, match="does not cross -3 dB between 50 and 60 Hz"):
        bandwidth_3db(plant, Q_MID, 0, low=50.0, high=60.0)


def test_direct_mode_opening_passes_the_demanded_flow_on_its_limiting_edge(parameters, rng):
    """``opening_for`` inverts ``flows``: both edges pass at least the demand, one exactly."""
    valve = ServoValve(parameters.valve)
    fluid = parameters.fluid
    ps, pt = fluid.supply_pressure, fluid.tank_pressure
    p_a, p_b = rng.uniform(pt + 5e5, ps - 5e5, (2, 200))
    ratio = rng.uniform(0.5, 1.5, 200)
    demand = rng.uniform(-1.0, 1.0, 200) * 0.3 * parameters.valve.rated_flow
    opening = valve.opening_for(demand, p_a, p_b, ps, pt, ratio)
    assert np.all(np.abs(opening) <= 1.0)  # 30 % of the rated flow fits at these drops
    q_a, q_b = valve.flows(opening, p_a, p_b, ps, pt)
    np.testing.assert_array_equal(
        np.sign(q_a), np.sign(demand), err_msg="direction of chamber A's flow against the demand"
    )
    np.testing.assert_array_equal(
        np.sign(q_b), -np.sign(demand), err_msg="direction of chamber B's flow against the demand"
    )
    excess_a = np.abs(q_a) / np.abs(demand) - 1.0
    excess_b = np.abs(q_b) / (ratio * np.abs(demand)) - 1.0
    assert np.all(excess_a > -1e-12) and np.all(excess_b > -1e-12)
    np.testing.assert_allclose(
        np.minimum(excess_a, excess_b),
        0.0,
        atol=1e-12,
        err_msg="the limiting edge passes the demand exactly",
    )


def test_direct_mode_settles_at_the_commanded_torque_on_the_rotary_joints(parameters, robot):
    """Without pressure feedback the rotary drives still reach the command: at the target
    pressures both (symmetric) edges pass exactly the leakage flow. Measured: 100 % and 99.9 %
    after 1 s; the cylinder, whose edges differ by its area ratio, only 55 %."""
    direct = dataclasses.replace(  # the supply the static inverse assumes
        parameters,
        inner_loop=dataclasses.replace(parameters.inner_loop, mode="direct"),
        supply=SupplyParameters(),
    )
    plant = HydraulicPlant(robot, direct)
    for joint, step in ((0, 2.0), (1, 10.0)):
        t, torque = blocked_step_response(plant, Q_MID, joint, step, duration=1.0, h=2e-4)
        assert abs(torque[-1] - torque[0] - step) < 5e-3 * step, (joint, torque[-1] - torque[0])
        assert abs(torque[50] - torque[0]) < 0.7 * step  # not a loop: slower than 20 Hz
    t, torque = blocked_step_response(plant, Q_MID, 2, 5.0, duration=1.0, h=2e-4)
    assert 0.2 * 5.0 < torque[-1] - torque[0] < 0.9 * 5.0



def _bench_case(mode, payload_time=0.4, elements=False):
    """paper-bench with the payload step at ``payload_time`` and the inner loop in ``mode``.

    ``elements``: with :func:`every_element_on`.
    """
    scenario = load_scenario("paper-bench")
    hydraulics = scenario.hydraulics
    loop = dataclasses.replace(hydraulics.inner_loop, mode=mode)
    hydraulics = dataclasses.replace(hydraulics, inner_loop=loop)
    return dataclasses.replace(
        scenario,
        payload=PayloadSchedule([0.0, payload_time], [0.0, 2.0]),
        hydraulics=every_element_on(hydraulics) if elements else hydraulics,
        dynamics="pinocchio",
    )


@pytest.mark.parametrize(
    "name, mode, q3, elements",
    [
        ("pd", "torque", None, False),
        ("smc", "torque", None, False),
        ("nnsmc", "torque", None, False),
        ("nnsmc_auto", "torque", None, False),
        ("smc", "direct", None, False),
        ("pd", "torque", 0.06, False),  # starts inside joint 3's end stop
        ("pd", "valve", None, False),
        ("smc", "valve", None, False),
        ("nnsmc", "valve", None, False),
        ("nnsmc", "torque", None, True),
        ("smc", "direct", None, True),
        ("nnsmc", "valve", None, True),
        ("pd", "torque", None, True),
        ("smc", "valve", None, True),
    ],
)
def test_native_equals_python_on_the_bench(name, mode, q3, elements):
    """The kernel's bench is the Python one: runs, hydraulic signals and final state to 1e-9.

    In every inner-loop mode, and with every optional element on (:func:`every_element_on`).
    With ``dynamics = "pinocchio"``, the same arithmetic as the Python engine: the error-controlled
    steps amplify the generated dynamics' last-bit differences where the right-hand side switches
    (a valve edge, the inner loop's branch), 1e-8 rad over 1 s of PD
    (:func:`test_the_generated_dynamics_move_the_bench_within_its_own_sensitivity`).

    Over 1 s: the NNSMC's chattering loop on the bench amplifies the engines' last-bit
    differences of its adaptation (1e-15 at first) tenfold about every 0.7 s (they pass 1e-9 at
    4 s and are macroscopic after 12 s; the bench's torque sources and the other controllers stay
    bit-identical over 20 s). With its valves saturated (valve mode), or with the seals' friction
    and the valve's play on, the error-controlled steps amplify the sliding-mode laws' last-bit
    differences much faster (NNSMC: 2e-9 rad after 0.11 s in valve mode): those cases are compared
    on fixed RK4 substeps, which the kernel runs too; PD with every element on keeps the
    error-controlled steps.
    """
    scenario = _bench_case(mode, elements=elements)
    if (name == "nnsmc" and mode == "valve") or (elements and name != "pd"):
        hydraulics = dataclasses.replace(scenario.hydraulics, substeps=4)
        scenario = dataclasses.replace(scenario, hydraulics=hydraulics)
    results, plants = {}, {}
    for engine in ("native", "python"):
        spec = controller_run(scenario, name, duration=1.0)
        if q3 is not None:
            spec = dataclasses.replace(spec, q0=np.array([spec.q0[0], spec.q0[1], q3]))
        results[engine], plants[engine] = execute(spec, engine), spec.plant
    native, python = results["native"], results["python"]
    assert_same_run(native, python, f"{name} {mode}")
    assert sorted(native.signals) == sorted(python.signals)
    for signal, expected in python.signals.items():
        scale = max(1.0, float(np.max(np.abs(expected))))
        np.testing.assert_allclose(
            native.signals[signal], expected, rtol=0.0, atol=1e-9 * scale, err_msg=signal
        )
    # The whole final state, field by field: what the kernel handed back (restore_state) against
    # what the Python run left.
    final = {engine: plant.final_state() for engine, plant in plants.items()}
    for field in dataclasses.fields(final["python"]):
        expected = np.asarray(getattr(final["python"], field.name), dtype=float)
        actual = np.asarray(getattr(final["native"], field.name), dtype=float)
        finite = expected[np.isfinite(expected)]
        scale = max(1.0, float(np.max(np.abs(finite)))) if finite.size else 1.0
        np.testing.assert_allclose(
            actual,
            expected,
            rtol=1e-9,
            atol=1e-9 * scale,
            err_msg=f"{name} {mode}: final {field.name}, native against python",
        )
    assert plants["native"].mass == plants["python"].mass == 2.0
    if q3 is not None:
        assert np.abs(python.signals["stop_torque"][:, 2]).max() > 10.0  # the stop acts
    if mode != "torque":
        assert python.metadata["hydraulics"].count(f"inner_loop='{mode}'") == 1


def test_the_generated_dynamics_move_the_bench_within_its_own_sensitivity():
    """The generated dynamics (the native default) differ from Pinocchio's calls in the last bits;
    the bench's error-controlled steps turn that into differences of the order of their tolerance,
    as does a 1e-15 rad change of the start in the same engine: both far below an encoder count."""
    scenario = _bench_case("torque")
    runs = {}
    for dynamics, shift in (("pinocchio", 0.0), ("generated", 0.0), ("pinocchio", 1e-15)):
        spec = controller_run(dataclasses.replace(scenario, dynamics=dynamics), "pd", duration=1.0)
        spec = dataclasses.replace(spec, q0=spec.q0 + shift)
        runs[dynamics, shift] = execute(spec, "native").q
    reference = runs["pinocchio", 0.0]
    generated = np.abs(runs["generated", 0.0] - reference).max()
    shifted = np.abs(runs["pinocchio", 1e-15] - reference).max()
    assert generated < 1e-6 and shifted < 1e-6, (generated, shifted)
    assert generated < 100 * max(shifted, 1e-12), (generated, shifted)


def test_bench_batch_on_two_threads_equals_runs_alone():
    scenario = _bench_case("torque")
    specs = [controller_run(scenario, name, duration=0.3) for name in ("pd", "smc", "nnsmc")]
    alone = [
        execute(controller_run(scenario, name, duration=0.3), "native")
        for name in ("pd", "smc", "nnsmc")
    ]
    for batch, single in zip(execute_many(specs, "native", threads=2), alone, strict=True):
        assert not isinstance(batch, Exception)
        np.testing.assert_array_equal(
            batch.q, single.q, err_msg="q of a batch run against the run alone"
        )
        np.testing.assert_array_equal(
            batch.signals["p_a"],
            single.signals["p_a"],
            err_msg="p_a of a batch run against the run alone",
        )


def test_inner_loop_reads_the_plants_fluid_and_arrays(parameters, robot):
    """No copy: the loop holds the very fluid and actuator arrays the plant's rhs and kernel read."""
    plant = HydraulicPlant(robot, parameters)
    loop = plant.inner_loop
    assert loop.fluid is plant.parameters.fluid and loop.arrays is plant.arrays
    assert loop.bulk_modulus == plant.parameters.fluid.bulk_modulus
    plant.arrays.leakage[0] *= 2.0  # one array, so a change reaches the loop too
    assert loop.leakage[0] == plant.arrays.leakage[0]


def test_native_refuses_a_replaced_inner_loop_and_auto_falls_back():
    spec = controller_run(load_scenario("paper-bench"), "pd", duration=0.01)
    spec.plant.inner_loop = _CentredValve()
    assert unsupported(spec) == "the hydraulic plant's _CentredValve is not the built-in InnerLoop"
    with pytest.raises(ConfigurationError, match="_CentredValve is not the built-in InnerLoop"):
        execute(spec, "native")
    result = execute(spec, "auto")
    np.testing.assert_array_equal(
        result.signals["valve_command"],
        0.0,
        err_msg="auto ran the replaced inner loop, whose valve stays centred",
    )


def test_native_refuses_a_plant_whose_parts_disagree():
    spec = controller_run(load_scenario("paper-bench"), "pd", duration=0.01)
    loop = spec.plant.inner_loop
    stiffer = dataclasses.replace(loop.fluid, bulk_modulus=2.0 * loop.bulk_modulus)
    spec.plant.inner_loop = dataclasses.replace(loop, fluid=stiffer)
    assert "changed apart from the plant" in unsupported(spec)
    spec.plant.inner_loop = loop
    assert unsupported(spec) is None
    spec.plant.valve = ServoValve(dataclasses.replace(loop.valve.parameters, damping=0.5))
    assert "changed apart from the plant" in unsupported(spec)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda plant: sine_response(plant, Q_MID, 0, 0.0), "frequency must be a finite number > 0"),
        (lambda plant: sine_response(plant, Q_MID, 0, 20.0, amplitude=0.0), "amplitude must be"),
        (lambda plant: sine_response(plant, Q_MID, 0, 20.0, cycles=1), "cycles must be an integer >= 2"),
        (lambda plant: sine_response(plant, Q_MID, 3, 20.0), r"joint must be an integer in \[0, 3\)"),
        (
            lambda plant: sine_response(plant, Q_MID, 0, 20.0, h=0.01),
            "too long for this bench's fastest",
        ),
        (lambda plant: blocked_step_response(plant, Q_MID, 0, 1.0, duration=-1.0), "0 < h <= duration"),
        (lambda plant: bandwidth_3db(plant, Q_MID, 0, low=30.0, high=20.0), "0 < low < high"),
    ],
)
def test_bandwidth_measures_refuse_bad_arguments(parameters, robot, call, message):
    with pytest.raises(ConfigurationError, match=message):
        call(HydraulicPlant(robot, parameters))


def test_hydraulic_parameters_refuse_bad_values_built_in_python(parameters):
    modes = r"\['torque', 'direct', 'valve'\]"
    with pytest.raises(ConfigurationError, match=rf"mode must be one of {modes}, got 'Direct'"):
        dataclasses.replace(parameters.inner_loop, mode="Direct")
    with pytest.raises(ConfigurationError, match="substeps must be an integer >= 1, or None"):
        dataclasses.replace(parameters, substeps=0)


def test_substeps_meant_for_torque_sources_are_refused_on_the_bench(tmp_path):
    scenario = load_scenario("paper-bench")
    controller = make_controller("pd", load_robot(scenario.robot), scenario.dt)
    with pytest.raises(ConfigurationError, match=r"substeps=4 .* \[hydraulics\] substeps"):
        simulate(scenario, controller, substeps=4, duration=0.01)
    with pytest.raises(ConfigurationError, match=r"substeps=3 .* \[hydraulics\] substeps"):
        simulate(dataclasses.replace(scenario, substeps=3), controller, duration=0.01)
    with pytest.raises(ConfigurationError, match="mode='sampled' only"):
        simulate(scenario, controller, mode="continuous", measurement=False, duration=0.01)
    text = (scenario_dir() / "paper-bench.toml").read_text()
    path = tmp_path / "bench.toml"
    path.write_text(text.replace("dt = 0.001", "dt = 0.001\nsubsteps = 4", 1))
    with pytest.raises(ConfigurationError, match="substeps: sets the torque sources"):
        load_scenario(path)


def test_scaling_beta_and_the_valve_and_loop_bandwidths_together_approaches_the_torque_source():
    """Scaling beta, the valve and force-loop bandwidths together by s, the bench tends to paper-exp.

    With the oil's air and the pump's supply taken out (an ideal supply, liquid oil): those do
    not scale with beta. beta alone does not converge either: SMC's largest joint-3 deviation from
    paper-exp grew from 0.20 deg at x1 to 8.3 deg at x100 over 20 s (issue 17).
    """
    bench, source = load_scenario("paper-bench"), load_scenario("paper-exp")
    reference = execute(
        dataclasses.replace(controller_run(source, "smc", duration=0.3), measurement=None),
        "python",
    )
    liquid = dataclasses.replace(
        bench.hydraulics,
        fluid=dataclasses.replace(bench.hydraulics.fluid, air_fraction=0.0),
        supply=SupplyParameters(),
    )
    errors = []
    for scale in (1.0, 4.0, 16.0):
        scenario = dataclasses.replace(
            bench, hydraulics=liquid.scaled(scale, scale, scale), measurement=None
        )
        result = execute(controller_run(scenario, "smc", duration=0.3), "native")
        errors.append(float(np.abs(result.q - reference.q).max()))
    assert errors[0] > errors[1] > errors[2], errors
    assert errors[2] < 0.25 * errors[0], errors


def _bench_file(tmp_path, name, lines):
    """paper-bench with ``lines`` added to its ``[hydraulics]`` table, as a scenario file."""
    text = (scenario_dir() / "paper-bench.toml").read_text()
    path = tmp_path / name
    path.write_text(text.replace('parameters = "bench"', 'parameters = "bench"\n' + lines, 1))
    return path


def _reference_difference(scenario, name, substeps, duration=1.0):
    """Largest ``|q|`` difference [rad] of a native run with the error-controlled steps against
    a fixed-step RK4 reference at ``substeps`` per period."""
    runs = []
    for count in (None, substeps):
        hydraulics = dataclasses.replace(scenario.hydraulics, substeps=count)
        case = dataclasses.replace(scenario, hydraulics=hydraulics, measurement=None)
        runs.append(execute(controller_run(case, name, duration=duration), "native"))
    return float(np.abs(runs[0].q - runs[1].q).max())


ACCURACY = 1e-6
"""[rad]: a run is accurate when a fixed-step RK4 reference at ``h |lambda| <= 0.25`` moves ``q``
by less. 1e-6 rad is 1/300 of an encoder count (2 pi / 20000 = 3.1e-4 rad) and 1/17 of the
0.001 deg to which the metrics are printed."""


@pytest.mark.parametrize("name", ["smc", "nnsmc"])
def test_a_1_khz_valve_runs_accurately(tmp_path, name):
    """``[hydraulics] valve_frequency = 1000`` (issue 17): the fixed 2 RK4 substeps of old gave
    ``h omega_v = 3.14`` for the spool's 6283 1/s, past RK4's stability bound, and went NaN; the
    error-controlled steps follow it."""
    scenario = load_scenario(_bench_file(tmp_path, "valve.toml", "valve_frequency = 1000.0"))
    assert scenario.hydraulics.substeps is None
    reference = math.ceil(scenario.dt * 2 * math.pi * 1000.0 / 0.25)
    difference = _reference_difference(scenario, name, reference)
    assert difference < ACCURACY, (reference, difference)


def test_a_1_khz_valve_runs_the_same_in_both_engines(tmp_path):
    scenario = load_scenario(_bench_file(tmp_path, "valve.toml", "valve_frequency = 1000.0"))
    scenario = dataclasses.replace(scenario, dynamics="pinocchio")
    results, plants = {}, {}
    for engine in ("native", "python"):
        spec = controller_run(scenario, "smc", duration=1.0)
        results[engine], plants[engine] = execute(spec, engine), spec.plant
    assert_same_run(results["native"], results["python"], "1 kHz valve")
    np.testing.assert_allclose(
        plants["native"].state, plants["python"].state, rtol=1e-9, err_msg="final plant state"
    )


def test_a_stiffer_bench_than_the_steps_allow_refuses_by_name(tmp_path):
    """A 10 MHz spool needs about 19,000 Dormand-Prince steps per period: the loader refuses,
    naming the key, and so does a sweep's axis when its run starts. (The oil alone cannot get
    there: its air caps the effective bulk modulus at 5.11e10 Pa at 50 bar whatever the liquid's.)"""
    path = _bench_file(tmp_path, "stiff.toml", "valve_frequency = 1e7")
    with pytest.raises(
        SchemaError,
        match=r"stiff.toml:\d+: hydraulics.valve_frequency: valve_frequency = 1e\+07 makes the "
        r"bench need \d+ steps per 0.001 s control period \(its fastest mode, \|lambda\| = "
        r"\d.\d+e\+07 1/s, at the Dormand-Prince stability bound h \|lambda\| <= 3.3066\), more "
        r"than the 4096",
    ):
        load_scenario(path)
    bench = load_scenario("paper-bench")
    scaled = bench.hydraulics.scaled(valve_bandwidth=1.25e5)
    scenario = dataclasses.replace(bench, hydraulics=scaled)
    with pytest.raises(StepTooStiffError, match=r"valve_frequency = 1e\+07 Hz") as e:
        execute(controller_run(scenario, "smc", duration=0.01), "native")
    assert e.value.substeps > e.value.maximum == 4096


def test_a_1_khz_force_loop_runs_within_a_third_of_an_encoder_count(tmp_path):
    """``force_bandwidth = 1000`` Hz (issue 17: the 200-1000 Hz loops were not checked): 2.0e-5 rad
    from RK4 at 1024 substeps over 0.3 s of SMC, which itself moves by 5.5e-8 rad from 256."""
    scenario = load_scenario(_bench_file(tmp_path, "loop.toml", "force_bandwidth = 1000.0"))
    difference = _reference_difference(scenario, "smc", 1024, duration=0.3)
    assert difference < 1e-4, difference


@pytest.mark.parametrize("scale, reference, duration", [(100.0, 1024, 0.3), (1000.0, 1024, 0.05)])
def test_a_stiffer_oil_runs_accurately(tmp_path, scale, reference, duration):
    """``beta`` x100 and x1000 (issue 17: x1000 went unstable with RK4 substeps chosen at the
    start) run under error control, within a third of an encoder count of a fine RK4 reference.

    Measured against RK4 at 1024 substeps: 5.1e-5 rad (x100, 0.3 s) and 8.8e-6 rad (x1000,
    0.05 s). Not the 1e-6 of the bench's own oil: the stiff chambers switch their valve edges
    faster, and the error control converges slowly over those kinks (2.4e-5 and 1.1e-5 rad for
    x100 at rtol 1e-8 and 1e-9, while RK4 itself moves by 1.4e-6 rad from 256 to 1024 substeps).
    """
    beta = 6.9e8 * scale
    scenario = load_scenario(_bench_file(tmp_path, "stiff.toml", f"bulk_modulus = {beta:g}"))
    difference = _reference_difference(scenario, "smc", reference, duration=duration)
    assert difference < 1e-4, difference


def test_torque_capacity_is_eq_5_with_the_chambers_at_the_rails(parameters, robot, rng):
    """The capacity is the torque the plant's own eq. (5) delivers with a at p_s, b at p_t and back."""
    plant = HydraulicPlant(robot, parameters)
    capacity = plant.torque_capacity()
    fluid, n = parameters.fluid, robot.nv
    ps, pt = fluid.supply_pressure, fluid.tank_pressure
    low, high = np.deg2rad([-60.0, -30.0, 1.0]), np.deg2rad([60.0, 60.0, 80.0])
    for q in rng.uniform(low, high, (10, n)):
        delivered = []
        for p_a, p_b in ((ps, pt), (pt, ps)):
            x = np.concatenate((q, np.zeros(n), np.ones(2 * n), np.zeros(2 * n), [ps]))
            x = plant.with_pressures(x, np.full(n, p_a), np.full(n, p_b))
            terms = plant.terms(x, np.zeros(n))
            delivered.append(terms.torque - terms.stop_torque)  # the structure's, not the actuator's
        lowest, highest = capacity.bounds(q)
        np.testing.assert_allclose(lowest[0], np.minimum(*delivered), rtol=1e-12, err_msg=str(q))
        np.testing.assert_allclose(highest[0], np.maximum(*delivered), rtol=1e-12, err_msg=str(q))


def test_a_bench_run_reports_its_commands_beyond_capacity(tmp_path):
    """NNSMC on paper-bench commands beyond what the actuators can give; saved runs say so too."""
    from nnsmc_pin.commands.report import saturation_warnings
    from nnsmc_pin.metrics import torque_capacity, tracking_metrics
    from nnsmc_pin.simulation.result import SimulationResult

    result = execute(controller_run(load_scenario("paper-bench"), "nnsmc"), "native")
    lowest, highest = torque_capacity(result)
    # a load that drives a chamber past the supply delivers more than the stall torque, but never
    # more than the port reliefs and the vapour pressure allow
    hydraulic = result.tau - result.signals["stop_torque"]
    ports = load_scenario("paper-bench").hydraulics.port_valves
    plant = HydraulicPlant(load_robot("manipulator_3dof"), load_scenario("paper-bench").hydraulics)
    ceiling = dataclasses.replace(
        plant.torque_capacity(),
        supply_pressure=ports.relief_pressure + ports.relief_override,
        tank_pressure=plant.oil.vapour_pressure,
    )
    q = result.q
    widest = np.array([ceiling.bounds(row) for row in q])  # (rows, 2, 1, n)
    slack = 1e-9 * np.abs(highest).max()
    assert np.all(hydraulic >= widest[:, 0, 0] - slack) and np.all(hydraulic <= widest[:, 1, 0] + slack)
    assert np.any(hydraulic > highest + 1.0) or np.any(hydraulic < lowest - 1.0)  # it does exceed
    share = tracking_metrics(result).over_capacity
    assert np.all(share > result.saturation), (share, result.saturation)  # beyond the valves' share
    loaded = SimulationResult.load_npz(result.save_npz(tmp_path / "nnsmc.npz"))
    np.testing.assert_array_equal(
        tracking_metrics(loaded).over_capacity,
        share,
        err_msg="over_capacity after save_npz and load_npz",
    )
    (line,) = saturation_warnings([loaded])
    assert line.startswith("warning: nnsmc saturated its valves: joint 1 in"), line
    assert "it commanded more than its actuators' capacity: joint 1 in" in line, line
    assert "(capacity -20 to +20 N m)" in line and "(capacity -120 to +120 N m)" in line, line
    joint3 = r"joint 3 in [\d.]+ % of the samples \(capacity -[\d.]+ to \+[\d.]+ N m at \d+ deg, "
    assert re.search(joint3, line), line
    assert "inf" not in line, line


def test_the_free_arms_coupled_modes_are_those_of_the_linearized_bench(parameters, robot):
    """The README's modes at ``q = (0, 20, 40) deg``, 2 kg: single-joint and coupled.

    Each joint alone (the others held): ``sqrt(K_ii / M_ii)``. The free arm: the generalized
    eigenvalues of the closed chambers' springs plus gravity's, ``(K + dG/dq) phi = omega^2 M phi``,
    which must be the oscillatory modes of the whole bench's linearized right-hand side with the
    spools held centred (the 80 Hz spool modes aside; leakage damps them, so compare ``|lambda|``).
    """
    plant = HydraulicPlant(robot, parameters, PayloadSchedule([0.0], [2.0]))
    plant.load_payload(2.0)
    single = plant.natural_frequencies(Q_MID) / (2 * math.pi)
    np.testing.assert_allclose(single, [2.311, 5.425, 23.403], rtol=1e-3, err_msg="single-joint")
    inertia = pin.crba(plant.model, plant._data, Q_MID)
    inertia = np.triu(inertia) + np.triu(inertia, 1).T
    stiffness = np.diag(plant.chamber_stiffness(Q_MID))
    stiffness += pin.computeGeneralizedGravityDerivatives(plant.model, plant._data, Q_MID)
    coupled = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(inertia, stiffness)).real))
    coupled /= 2 * math.pi
    np.testing.assert_allclose(coupled, [2.311, 5.312, 35.26], rtol=1e-3, err_msg="coupled")
    plant.inner_loop = _CentredValve()
    plant.reset(Q_MID, np.zeros(3))
    values = np.linalg.eigvals(plant.jacobian_matrix(plant.state.copy(), plant.tau_ref))
    oscillating = np.sort(np.abs(values[values.imag > 1e-6])) / (2 * math.pi)
    np.testing.assert_allclose(oscillating[:3], coupled, rtol=2e-3, err_msg="linearized bench")
    np.testing.assert_allclose(oscillating[3:], 80.0, rtol=1e-6, err_msg="the spools")


@pytest.mark.parametrize("engine", ["native", "python"])
def test_a_period_that_needs_more_steps_than_allowed_refuses_in_the_run(monkeypatch, engine):
    """The in-run refusal, which the start's probe usually pre-empts: with the probe blinded and
    2 steps allowed per period, the bench's first opening spool needs more (3 or 4 in 46 of the
    first 500 periods under the step-size rule of step_control.py; 5 under the bench's former one)."""
    from nnsmc_pin.plant.hydraulics import linear_analysis, stepping

    monkeypatch.setattr(stepping, "MAX_STEPS", 2)
    monkeypatch.setattr(linear_analysis, "fastest_mode", lambda plant, states: 0.0)
    scenario = _bench_case("torque")
    with pytest.raises(StepTooStiffError, match=r"took more than 2 steps in one 0.001 s control period"):
        execute(controller_run(scenario, "smc", duration=0.5), engine)
