"""Scenarios as data: payload ramps and rigid payloads, [nominal], actuator limits, metric windows,
and logs that replay exactly (issue 9, sections 2 to 4)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pinocchio as pin
import pytest

from nnsmc_pin import load_robot
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.metrics import (
    METRICS_UNITS,
    metric_windows,
    metrics_rows,
    tracking_metrics,
    write_metrics_csv,
)
from nnsmc_pin.plant.actuators import ActuatorLimits
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.plant.plant import Plant
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.experiment import controller_run, run_comparison
from nnsmc_pin.trajectory import ReferenceSample


def test_linear_payload_is_sampled_at_the_control_instants():
    schedule = PayloadSchedule(np.array([0.0, 1.0, 2.0]), np.array([0.0, 0.0, 2.0]), "linear")
    dt, steps = 0.01, 300
    first, masses = schedule.changes(dt, steps)
    per_period = masses[np.searchsorted(first, np.arange(steps), side="right") - 1]
    expected = np.interp(np.arange(steps) * dt, schedule.times, schedule.masses)
    np.testing.assert_allclose(per_period, expected, rtol=0, atol=1e-15, err_msg="ZOH of the ramp")
    assert first[0] == 0 and np.all(np.diff(first) > 0), first
    assert schedule.step_time == 1.0 and schedule.settle_time == 2.0


def test_previous_payload_steps_at_the_first_instant_at_or_after_the_switch():
    schedule = PayloadSchedule(np.array([0.0, 0.0105, 0.02]), np.array([0.0, 1.0, 3.0]))
    first, masses = schedule.changes(0.001, 100)
    assert first.tolist() == [0, 11, 20] and masses.tolist() == [0.0, 1.0, 3.0]
    assert schedule.step_time == pytest.approx(0.0105) and schedule.settle_time == 0.02


@pytest.mark.parametrize("interpolation", ["linear", "previous"])
@pytest.mark.parametrize("delay", [-0.5, -1.5, 0.75])
@pytest.mark.parametrize("masses", [[0.5, 0.5, 2.0], [0.0, 1.0, 3.0]])
def test_shifted_and_scaled_profiles_keep_their_shape(delay, masses, interpolation):
    schedule = PayloadSchedule(np.array([0.0, 1.0, 2.0]), np.array(masses), interpolation)
    moved = schedule.shifted(delay).scaled(2.0)
    for t in np.linspace(0.0, 4.0, 81):
        expected = 2.0 * schedule.mass_at(max(t - delay, 0.0))
        assert moved.mass_at(t) == pytest.approx(expected, abs=1e-12), (t, moved)


def test_a_scaled_rigid_payload_keeps_its_density():
    inertia = np.diag([0.02, 0.03, 0.01])
    schedule = PayloadSchedule(np.array([0.0, 1.0]), np.array([0.0, 2.0]), inertia=inertia)
    np.testing.assert_allclose(
        schedule.scaled(3.0).inertia_per_kg, inertia / 2.0, rtol=1e-15, err_msg="per kg"
    )


@pytest.mark.parametrize("robot_name", ["manipulator_3dof", "ur5"])
def test_rigid_payload_adds_its_kinetic_energy(robot_name):
    """A payload of mass m at offset c with inertia I adds 1/2 m |v_c|^2 + 1/2 w^T I w.

    On the UR5 the end-effector frame is rotated against its joint, which tests ``R I R^T``.
    """
    robot = load_robot(robot_name)
    rng = np.random.default_rng(3)
    offset = np.array([0.05, -0.02, 0.1])
    inertia = np.diag([0.02, 0.03, 0.01])  # at 2 kg
    schedule = PayloadSchedule(np.zeros(1), np.array([2.0]), offset=offset, inertia=inertia)
    plant, bare = Plant(robot, schedule), Plant(robot)
    for _ in range(5):
        q, v = rng.uniform(-1.0, 1.0, robot.nv), rng.uniform(-1.0, 1.0, robot.nv)
        added = plant.energy(q, v)[0] - bare.energy(q, v)[0]
        model, data = robot.model, robot.model.createData()
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        frame = model.getFrameId(robot.ee_frame)
        velocity = pin.getFrameVelocity(model, data, frame, pin.ReferenceFrame.LOCAL)
        v_c = velocity.linear + np.cross(velocity.angular, offset)
        expected = 0.5 * 2.0 * v_c @ v_c + 0.5 * velocity.angular @ inertia @ velocity.angular
        np.testing.assert_allclose(added, expected, rtol=1e-12, err_msg="payload kinetic energy")


def test_nominal_model_error_reaches_the_controller_only():
    scenario = load_scenario("ramp-waypoints")
    spec = controller_run(scenario, "smc")
    true_masses = [spec.plant.robot.model.inertias[j].mass for j in range(1, 4)]
    nominal_masses = [spec.controller.robot.model.inertias[j].mass for j in range(1, 4)]
    np.testing.assert_allclose(
        nominal_masses, 0.7 * np.array(true_masses), rtol=1e-14, err_msg="[nominal]"
    )
    known = dataclasses.replace(scenario, nominal=dataclasses.replace(scenario.nominal, payload=1.5))
    carried = controller_run(known, "smc").controller.robot.total_mass
    assert carried == pytest.approx(0.7 * sum(true_masses) + 1.5)


def test_default_torque_limits_are_the_urdf_effort_limits():
    for name in ("manipulator_3dof", "ur5"):
        robot = load_robot(name)
        np.testing.assert_array_equal(
            ActuatorLimits.of(robot).torque, np.array(robot.model.effortLimit), err_msg=name
        )
    robot = load_robot()
    robot.model.effortLimit = np.array([0.0, np.inf, 30.0])  # no limit in the URDF: unlimited
    limits = ActuatorLimits.of(robot)
    np.testing.assert_array_equal(limits.torque, [np.inf, np.inf, 30.0], err_msg="0 and inf")
    np.testing.assert_array_equal(
        limits.clip(np.array([-1e6, 1e6, 31.0])), [-1e6, 1e6, 30.0], err_msg="clipped to the URDF limits"
    )


@pytest.fixture(scope="module")
def saturated():
    """paper-exp for 6 s with joint 2's drive limited to 43.5 N m; SMC's command peaks at 43.9 N m
    (gravity at the lowest pose), so the limit acts near each peak. (At 42 N m the arm falls.)"""
    scenario = dataclasses.replace(
        load_scenario("paper-exp"), duration=6.0, torque_limit=np.array([500.0, 43.5, 500.0])
    )
    free = dataclasses.replace(scenario, torque_limit=None)
    return run_comparison(scenario, ["smc"])["smc"], run_comparison(free, ["smc"])["smc"]


def test_saturation_clips_the_applied_torque_and_changes_the_result(saturated):
    limited, free = saturated
    assert np.all(np.abs(limited.tau[:, 1]) <= 43.5), np.abs(limited.tau[:, 1]).max()
    assert np.abs(limited.tau_cmd[:, 1]).max() > 43.5
    assert limited.saturation[1] > 0.05 and limited.saturation[0] == 0.0, limited.saturation
    assert free.saturation.max() == 0.0
    worse = tracking_metrics(limited).rmse[1] / tracking_metrics(free).rmse[1]
    assert worse > 2.0, f"saturation should degrade joint 2's tracking, RMSE ratio {worse:.3g}"


def test_rate_limit_bounds_the_torque_slew():
    scenario = dataclasses.replace(
        load_scenario("paper-exp"), duration=1.0, rate_limit=np.array([200.0, 200.0, 200.0])
    )
    result = run_comparison(scenario, ["pd"])["pd"]
    slew = np.abs(np.diff(result.tau, axis=0)).max() / scenario.dt
    assert slew <= 200.0 * (1 + 1e-12), slew
    assert np.all(np.abs(result.tau[0]) <= 0.2 * (1 + 1e-12)), (
        f"starts from zero torque: {result.tau[0]}"
    )


def test_after_window_starts_when_the_ramp_ends():
    scenario = dataclasses.replace(load_scenario("ramp-waypoints"), duration=14.0)
    result = run_comparison(scenario, ["pd"])["pd"]
    windows = metric_windows(result)
    assert windows["before"] == (0.0, pytest.approx(8.001)) and windows["after"][0] == pytest.approx(
        12.0
    )
    explicit = metric_windows(result, windows={"late": (13.0, math.inf)})
    assert list(explicit) == ["whole", "late"]


def test_metrics_csv_header_carries_units(tmp_path):
    scenario = dataclasses.replace(load_scenario("paper-exp"), duration=0.2)
    result = run_comparison(scenario, ["pd"])["pd"]
    path = write_metrics_csv(metrics_rows([result]), tmp_path / "m.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[:3] == ["controller", "joint", "window"]
    assert header[3:] == [f"{name} [{unit}]" for name, unit in METRICS_UNITS.items()]


@pytest.mark.parametrize("scenario_name", ["paper-exp", "paper-sim"])
def test_logged_weights_replay_the_logged_torque(scenario_name):
    """Row k's weights, with row k's state and reference, give row k's command exactly."""
    scenario = dataclasses.replace(load_scenario(scenario_name), duration=0.5)
    spec = controller_run(scenario, "nnsmc")
    spec = dataclasses.replace(spec, q0=spec.q0 + 0.05)  # an initial error, so that every law adapts
    initial = {name: value.copy() for name, value in spec.controller.adapted_gains().items()}
    result = execute(spec, "python")
    replay = controller_run(scenario, "nnsmc").controller
    assert isinstance(replay, NeuralSlidingModeController)
    names = ["lambda1", "lambda2", "k1", "k2", "k3"]  # the weights; lambda_eqv follows from them
    for k in (0, 1, 7, 250, len(result.t) - 1):
        replay.weights.values[...] = np.array([result.gains[name][k] for name in names])
        ref = ReferenceSample(*(x[0] for x in _reference(spec, result.t[k])))
        tau = replay.torque(result.t[k], result.q[k], result.v[k], ref)
        np.testing.assert_allclose(tau, result.tau_cmd[k], rtol=1e-13, atol=1e-12, err_msg=f"row {k}")
    logged = result.metadata["initial_gains"]
    for name, value in initial.items():
        np.testing.assert_array_equal(logged[name], value, err_msg=f"initial {name}")
    assert any(not np.array_equal(result.gains[n][-1], initial[n]) for n in names), "no adaptation"


def _reference(spec, t):
    from nnsmc_pin.trajectory import reference_table

    return reference_table(spec.reference, np.array([t]))


def test_npz_keeps_commands_limits_and_metadata(tmp_path):
    scenario = dataclasses.replace(load_scenario("ramp-waypoints"), duration=0.3)
    result = run_comparison(scenario, ["nnsmc"])["nnsmc"]
    loaded = SimulationResult.load_npz(result.save_npz(tmp_path / "r.npz"))
    np.testing.assert_array_equal(loaded.tau_cmd, result.tau_cmd, err_msg="tau_cmd")
    np.testing.assert_array_equal(loaded.torque_limit, result.torque_limit, err_msg="limits")
    assert loaded.metadata["nominal"]["mass_scale"] == [0.7, 0.7, 0.7]
    assert loaded.metadata["payload"]["interpolation"] == "linear"
    assert set(loaded.metadata["initial_gains"]) == {
        "lambda1",
        "lambda2",
        "k1",
        "k2",
        "k3",
        "lambda_eqv",
    }


def test_ramp_nominal_and_waypoints_run_through_compare(tmp_path, capsys):
    from nnsmc_pin.cli import main

    out = tmp_path / "out"
    code = main(
        [
            "compare",
            "--scenario",
            "ramp-waypoints",
            "--duration",
            "13",
            "--out",
            str(out),
            "--controllers",
            "pd",
            "smc",
            "nnsmc",
        ]
    )
    assert code == 0, capsys.readouterr().err
    rows = (out / "metrics.csv").read_text().splitlines()
    windows = {row.split(",")[2] for row in rows[1:]}
    assert windows == {"whole", "before", "after"}, windows
    result = SimulationResult.load_npz(out / "nnsmc.npz")
    assert result.metadata["nominal"]["mass_scale"] == [0.7, 0.7, 0.7]
    ramp = result.payload_mass[(result.t > 8.0) & (result.t < 12.0)]
    assert np.all(np.diff(ramp) > 0.0) and 0.0 < ramp[0] < ramp[-1] < 2.0, "a ramp, not a step"


def test_ramp_nominal_and_waypoints_run_through_a_sweep_that_scales_the_profile(tmp_path, capsys):
    from nnsmc_pin.cli import main
    from nnsmc_pin.sweep.loading import load_sweep_spec

    spec_path = tmp_path / "ramp-sweep.toml"
    spec_path.write_text(
        'scenario = "ramp-waypoints"\nduration = 14.0\ncontrollers = ["smc", "nnsmc"]\n'
        "[grid]\npayload_mass = [1.0, 3.0]\npayload_step_time = [9.0]\n"
    )
    spec = load_sweep_spec(spec_path)
    run = spec.runs()[-1]
    payload = spec.run_scenario(run).payload
    assert payload.interpolation == "linear"
    # Scaled to 3 kg and shifted by +1 s: the ramp now runs from 9 s to 13 s.
    np.testing.assert_allclose(
        [payload.mass_at(t) for t in (8.5, 9.0, 11.0, 13.0)], [0.0, 0.0, 1.5, 3.0], err_msg="profile"
    )
    code = main(["sweep", str(spec_path), "--out", str(tmp_path / "sweep"), "--workers", "1"])
    assert code == 0, capsys.readouterr().err
    records = [json.loads(path.read_text()) for path in (tmp_path / "sweep" / "runs").glob("*.json")]
    assert len(records) == 4 and all(r["status"] == "ok" for r in records), records
    after = {m[1] for r in records for m in r["metrics"]}
    assert after == {"whole", "before", "after"}, after


def test_compare_warns_for_each_saturated_controller(saturated):
    from nnsmc_pin.commands.report import saturation_warnings

    limited, free = saturated
    lines = saturation_warnings([limited, free])
    assert len(lines) == 1 and lines[0].startswith("warning: smc saturated its actuators: joint 2 in")
    assert "(limit 43.5 N m)" in lines[0], lines[0]
