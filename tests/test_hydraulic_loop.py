"""The sampled torque loop (issue 17 §2): noisy sensors, a held command, a PI, both engines."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_hydraulics import Q_MID, _bench_case
from test_native import assert_same_run

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.plant.hydraulics import HydraulicPlant, load_hydraulic_parameters
from nnsmc_pin.plant.hydraulics.sensor_noise import pressure_noise, standard_normal
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.experiment import controller_run


def _sampled(parameters, **loop):
    return dataclasses.replace(parameters, inner_loop=dataclasses.replace(parameters.inner_loop, **loop))


def test_the_sensor_noise_is_a_reproducible_standard_normal():
    values = np.array([standard_normal(7, counter) for counter in range(20000)])
    assert abs(values.mean()) < 0.03 and abs(values.std() - 1.0) < 0.02
    assert abs(np.corrcoef(values[:-1], values[1:])[0, 1]) < 0.03  # white
    assert standard_normal(7, 123) == standard_normal(7, 123) != standard_normal(8, 123)
    noise_a, noise_b = pressure_noise(7, 5, 3, 2.0)
    np.testing.assert_array_equal(
        noise_a,
        [2.0 * standard_normal(7, 30 + i) for i in range(3)],
        err_msg="chamber A noise: counters 30-32 of seed 7",
    )
    np.testing.assert_array_equal(
        noise_b,
        [2.0 * standard_normal(7, 33 + i) for i in range(3)],
        err_msg="chamber B noise: counters 33-35 of seed 7",
    )


def test_the_sampled_loop_holds_its_command_and_integrates_its_error():
    """The command is the hold's sample, whatever the state does until the next; the PI's integral
    moves by ``T_s / T_i`` times the measured force error at each sample, ``rate dt`` per period."""
    parameters = _sampled(load_hydraulic_parameters(), rate=5000.0, integral_time=0.02)
    plant = HydraulicPlant(load_robot("manipulator_3dof"), parameters)
    plant.reset(Q_MID, np.zeros(3))
    tau = plant.tau_ref + np.array([1.0, 5.0, -2.0])
    plant.hold(tau, 1e-3)
    held = plant.loop_command.copy()
    y, jacobian = plant.kinematics(Q_MID)
    p_a, p_b = plant.pressures()
    error = plant.inner_loop.force_error(tau, jacobian, p_a, p_b)
    np.testing.assert_allclose(
        plant.loop_integral,
        (2e-4 / 0.02) * error,
        rtol=1e-12,
        err_msg="PI integral after one sample: T_s / T_i times the force error",
    )
    moved = plant.with_pressures(plant.state, p_a + 1e6, p_b - 1e6)
    np.testing.assert_array_equal(
        plant.terms(moved, tau).command, held, err_msg="the command is held between samples"
    )  # held, not recomputed
    plant.advance(0.0, Q_MID, np.zeros(3), 1e-3, 1)
    assert plant._sample == 5


def test_the_loop_refuses_a_rate_off_the_control_rate_and_settings_without_it():
    parameters = load_hydraulic_parameters()
    plant = HydraulicPlant(load_robot("manipulator_3dof"), _sampled(parameters, rate=4500.0))
    with pytest.raises(ConfigurationError, match=r"rate = 4500 Hz must be a whole multiple"):
        plant.substeps_for(1e-3, 1)
    with pytest.raises(ConfigurationError, match=r"pressure_noise = 10000.0 needs the sampled"):
        _sampled(parameters, pressure_noise=1e4)
    with pytest.raises(ConfigurationError, match=r"rate = 5000.0 samples the torque loop"):
        _sampled(parameters, rate=5000.0, mode="valve")


@pytest.mark.parametrize("name", ["pd", "smc"])
def test_native_equals_python_with_the_sampled_noisy_pi_loop(name):
    scenario = _bench_case("torque")
    hydraulics = _sampled(scenario.hydraulics, rate=5000.0, pressure_noise=1e4, integral_time=0.05)
    scenario = dataclasses.replace(scenario, hydraulics=hydraulics)
    results, plants = {}, {}
    for engine in ("native", "python"):
        spec = controller_run(scenario, name, duration=1.0)
        results[engine], plants[engine] = execute(spec, engine), spec.plant
    assert_same_run(results["native"], results["python"], f"{name} sampled loop")
    for signal in ("p_a", "valve_command", "spool"):
        np.testing.assert_allclose(
            results["native"].signals[signal],
            results["python"].signals[signal],
            rtol=0.0,
            atol=1e-9 * max(1.0, float(np.abs(results["python"].signals[signal]).max())),
            err_msg=f"{name}: signal {signal}, native against python",
        )
    np.testing.assert_allclose(
        plants["native"].state,
        plants["python"].state,
        rtol=1e-9,
        err_msg=f"{name}: final plant state, native against python",
    )
    for name_ in ("loop_command", "loop_integral"):  # the kernel hands its loop back
        np.testing.assert_allclose(
            getattr(plants["native"], name_),
            getattr(plants["python"], name_),
            rtol=1e-9,
            atol=1e-12,
            err_msg=f"{name}: {name_}, native against python",
        )
    assert plants["native"]._sample == plants["python"]._sample == 5000
    # the noise reaches the command: it differs from the noiseless loop's
    quiet = dataclasses.replace(scenario, hydraulics=_sampled(hydraulics, pressure_noise=0.0))
    quiet_run = execute(controller_run(quiet, name, duration=1.0), "native")
    assert (
        np.abs(quiet_run.signals["valve_command"] - results["native"].signals["valve_command"]).max()
        > 1e-4
    )


@pytest.mark.parametrize("engine", ["native", "python"])
def test_the_step_limit_counts_the_whole_period_over_the_loops_samples(monkeypatch, engine):
    """5 loop samples per period each take a step at least: 4 allowed per period refuses."""
    from nnsmc_pin.plant.hydraulics import linear_analysis, stepping

    monkeypatch.setattr(stepping, "MAX_STEPS", 4)
    monkeypatch.setattr(linear_analysis, "fastest_mode", lambda plant, states: 0.0)
    scenario = _bench_case("torque")
    scenario = dataclasses.replace(scenario, hydraulics=_sampled(scenario.hydraulics, rate=5000.0))
    with pytest.raises(ConfigurationError, match=r"took more than 4 steps in one 0.001 s control"):
        execute(controller_run(scenario, "smc", duration=0.01), engine)


def test_an_actuator_that_cannot_push_both_ways_is_refused():
    parameters = load_hydraulic_parameters()
    fluid = dataclasses.replace(parameters.fluid, tank_pressure=9e6)
    with pytest.raises(ConfigurationError, match=r"joint 3's actuator cannot push both ways"):
        HydraulicPlant(load_robot("manipulator_3dof"), dataclasses.replace(parameters, fluid=fluid))
