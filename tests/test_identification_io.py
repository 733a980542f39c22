"""Identification data in and model out: logs, filtering, the nominal file, the URDF (issue 27 §1)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from nnsmc_pin.exceptions import IdentificationError, SchemaError
from nnsmc_pin.identification import (
    FrictionParameters,
    InertialParameters,
    load_csv,
    load_log,
    prepare,
    read_nominal,
    write_nominal,
    write_urdf,
)
from nnsmc_pin.identification.data import bench_torque
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.scenario.scenario import load_scenario


def identified(robot) -> InertialParameters:
    """Parameters unlike the robot's: solid bodies with offsets, and friction."""
    rng = np.random.default_rng(3)
    bodies = []
    for body in InertialParameters.from_robot(robot).bodies:
        inertia = pin.Inertia(
            body[0] * 1.1, body[1:4] / body[0] + rng.normal(size=3) * 0.01, np.diag([0.01, 0.02, 0.025])
        )
        bodies.append(inertia.toDynamicParameters())
    friction = FrictionParameters(np.array([0.01, 0.2, 0.1]), np.array([0.003, 0.5, 0.2]))
    return InertialParameters(np.array(bodies), tuple(robot.joint_names), friction)


def write_csv(path, rows, header="t,q1,q2,q3,tau1,tau2,tau3"):
    path.write_text(header + "\n" + "\n".join(",".join(repr(float(x)) for x in r) for r in rows) + "\n")
    return path


def test_csv_and_npz_logs_read_with_their_convention(tmp_path):
    t = np.arange(200) * 0.01
    q = np.column_stack([np.sin(t), np.cos(t), t])
    tau = np.column_stack([t, 2 * t, 3 * t])
    rows = np.column_stack([t, q, tau])
    data = load_csv(write_csv(tmp_path / "arm.csv", rows))
    np.testing.assert_allclose(data.q, q, rtol=0, atol=0, err_msg="q1..q3 columns")
    np.testing.assert_allclose(data.tau, tau, rtol=0, atol=0, err_msg="tau1..tau3 columns")
    assert data.v is None and data.nv == 3
    shuffled = np.column_stack([tau[:, 2], t, q, tau[:, :2], np.cos(t), np.sin(t), t])
    data = load_csv(write_csv(tmp_path / "any.csv", shuffled, "tau3,t,q1,q2,q3,tau1,tau2,v1,v2,v3"))
    np.testing.assert_allclose(data.tau, tau, rtol=0, atol=0, err_msg="columns by name, any order")
    assert data.v is not None
    np.savez(tmp_path / "arm.npz", t=t, q=q, tau=tau)
    np.testing.assert_allclose(load_log(tmp_path / "arm.npz").q, q, rtol=0, atol=0, err_msg="npz q")


@pytest.mark.parametrize(
    ("header", "rows", "match"),
    [
        ("t,q1,q2,tau1", [[0.0, 0, 0, 0]], r"lacks \['tau2'\]"),
        ("t,q1,force1", [[0.0, 0, 0]], r"unknown column \['force1'\]"),
        ("t,q1,tau1", [[0.0, 0, 0], [0.1, "x", 0]], "line 3: .*write numbers only"),
        ("t,q1,tau1", [[0.0, 0, 0], [0.0, 0, 0]], r"t must increase, but t\[1\] = 0.0"),
        ("t,q1,tau1", [[0.0, 0, 0], [0.1, float("nan"), 0]], "q is not finite at sample 1"),
        ("t,q1,tau1,v1", [[0.0, 0, 0]], r"lacks \['v1'\]|cells"),
    ],
)
def test_csv_errors_name_the_file_and_what_is_wrong(tmp_path, header, rows, match):
    path = tmp_path / "bad.csv"
    path.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    with pytest.raises(IdentificationError, match=match) as error:
        load_csv(path)
    assert "bad.csv" in str(error.value)


def test_a_log_without_torques_is_refused(tmp_path):
    np.savez(tmp_path / "positions.npz", t=np.arange(5.0), q=np.zeros((5, 3)))
    with pytest.raises(IdentificationError, match="positions.npz.* no array tau"):
        load_log(tmp_path / "positions.npz")


def test_prepare_filters_differentiates_and_records(tmp_path):
    t = np.arange(4000) * 0.001
    q = np.column_stack([np.sin(2 * t), np.sin(3 * t), np.cos(t)])
    rng = np.random.default_rng(1)
    noisy = q + rng.normal(size=q.shape) * 1e-4
    data = load_csv(write_csv(tmp_path / "arm.csv", np.column_stack([t, noisy, np.zeros_like(q)])))
    prepared = prepare(data, cutoff_hz=5.0)
    assert prepared.filtering["cutoff_hz"] == 5.0 and "filtfilt" in prepared.filtering["filter"]
    assert prepared.filtering["trim_s"] == pytest.approx(0.6)
    exact = np.column_stack(
        [-4 * np.sin(2 * prepared.t), -9 * np.sin(3 * prepared.t), -np.cos(prepared.t)]
    )
    # 1e-4 rad of noise differentiated twice behind a 5 Hz filter, and the filter's own gain at
    # 0.5 Hz: within 0.5 % of the largest acceleration (9 rad/s^2).
    np.testing.assert_allclose(prepared.a, exact, rtol=0, atol=0.045, err_msg="a of filtered q")
    with pytest.raises(IdentificationError, match="Nyquist"):
        prepare(data, cutoff_hz=600.0)
    uneven = load_csv(write_csv(tmp_path / "uneven.csv", np.column_stack([t**1.1, q, q])))
    with pytest.raises(IdentificationError, match="not uniformly spaced"):
        prepare(uneven)


def test_nominal_file_round_trips_exactly(robot, tmp_path):
    params = identified(robot)
    path = write_nominal(
        params, tmp_path / "nominal.toml", "manipulator_3dof", {"note": 'a "quoted" note'}
    )
    back = read_nominal(path)
    np.testing.assert_allclose(
        back.parameters.vector(), params.vector(), rtol=1e-12, atol=0, err_msg="file"
    )
    assert np.array_equal(back.parameters.vector(), params.vector())  # repr round-trips the doubles
    assert back.provenance["note"] == 'a "quoted" note'
    model = back.parameters.apply(robot)
    q = np.array([0.3, -0.4, 0.9])
    np.testing.assert_allclose(
        model.mass_matrix(q), params.apply(robot).mass_matrix(q), rtol=1e-12, atol=0, err_msg="M"
    )
    (tmp_path / "broken.toml").write_text('format = "nnsmc-pin nominal model"\nversion = 1\n')
    with pytest.raises(Exception, match="broken.toml"):
        read_nominal(tmp_path / "broken.toml")


def test_written_urdf_gives_the_identified_dynamics(robot, tmp_path):
    params = identified(robot)
    path = write_urdf(None, params, tmp_path / "model.urdf")
    loaded = load_robot(path, ee_frame=robot.ee_frame)
    expected = params.apply(robot)
    rng = np.random.default_rng(5)
    for q, v in zip(rng.uniform(-1, 1, (5, 3)), rng.normal(size=(5, 3)), strict=True):
        for name, ours, theirs in (
            ("M", loaded.mass_matrix(q), expected.mass_matrix(q)),
            ("C", loaded.coriolis_matrix(q, v), expected.coriolis_matrix(q, v)),
            ("G", loaded.gravity(q), expected.gravity(q)),
        ):
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12, err_msg=f"{name} of the URDF")


def test_a_scenario_with_a_nominal_model_file_runs(robot, tmp_path):
    params = identified(robot)
    (tmp_path / "ident").mkdir()
    write_nominal(params, tmp_path / "ident" / "nominal.toml", "manipulator_3dof")
    scenario_file = tmp_path / "run.toml"
    scenario_file.write_text(
        'name = "ident-run"\nrobot = "manipulator_3dof"\nduration = 0.2\ndt = 0.001\n'
        "[reference]\noffset_deg = [0.0, 20.0, 40.0]\namplitude_deg = [30.0, 20.0, 20.0]\n"
        'period = [5.0, 5.0, 5.0]\n[nominal]\nmodel = "ident/nominal.toml"\n'
    )
    scenario = load_scenario(scenario_file)
    nominal = scenario.nominal_robot()
    np.testing.assert_allclose(
        np.array([nominal.model.inertias[j].toDynamicParameters() for j in (1, 2, 3)]),
        params.bodies,
        rtol=1e-12,
        atol=1e-15,
        err_msg="the controller's model has the file's inertias",
    )
    from nnsmc_pin.studies.experiment import run_controller

    runs = {engine: run_controller(scenario, "smc", engine=engine) for engine in ("python", "native")}
    assert runs["python"].metadata["nominal"]["model"].endswith("nominal.toml")
    np.testing.assert_allclose(
        runs["native"].q, runs["python"].q, rtol=0, atol=1e-9, err_msg="both engines read the model"
    )
    exact = run_controller(load_scenario("paper-exp"), "smc", duration=0.2, engine="python")
    assert not np.allclose(exact.tau[1:], runs["python"].tau[1 : len(exact.tau)])
    scenario_file.write_text(scenario_file.read_text().replace("ident/nominal", "missing/nominal"))
    with pytest.raises(SchemaError, match=r"model.*missing.*does not exist"):
        load_scenario(scenario_file)


def test_bench_torque_is_the_pressures_through_the_jacobian():
    from nnsmc_pin.plant.hydraulics.capacity import TorqueCapacity
    from nnsmc_pin.simulation.result import SimulationResult

    capacity = TorqueCapacity(
        1e7, 1e5, np.array([1e-4, 2e-4, 3e-4]), np.array([1e-4, 2e-4, 2e-4]), 2, (0.1, 0.3, 0.2, 1.6)
    )
    t = np.arange(3) * 0.001
    q = np.tile([0.0, 0.1, 0.8], (3, 1))
    p_a, p_b = np.full((3, 3), 5e6), np.full((3, 3), 2e6)
    result = SimulationResult(
        t,
        q,
        q * 0,
        q,
        q * 0,
        q * 0,
        np.zeros(3),
        signals={"p_a": p_a, "p_b": p_b},
        metadata={"torque_capacity": capacity.as_metadata()},
    )
    force = p_a * capacity.area_a - p_b * capacity.area_b
    expected = force * capacity.jacobian(q)
    np.testing.assert_allclose(
        bench_torque(result), expected, rtol=1e-15, atol=0, err_msg="J (p_a A_a - p_b A_b)"
    )
    assert expected[0, 2] < 0  # the cylinder's signed J_a3: extending it lowers q3
