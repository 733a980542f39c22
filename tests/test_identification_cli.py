"""``nnsmc-pin excite`` -> ``simulate`` -> ``identify`` on a short run (issue 27 §1)."""

from __future__ import annotations

import json

import numpy as np

from nnsmc_pin.cli import main
from nnsmc_pin.identification import read_nominal
from nnsmc_pin.model.inertial_parameters import InertialParameters
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.scenario.scenario import load_scenario


def test_excite_simulate_identify(tmp_path, capsys):
    scenario = tmp_path / "excite.toml"
    code = main(
        [
            "excite",
            "paper-exp",
            "--out",
            str(scenario),
            "--harmonics",
            "2",
            "--period",
            "4",
            "--periods",
            "1",
            "--iterations",
            "8",
        ]
    )
    assert code == 0, capsys.readouterr().err
    err = capsys.readouterr().err
    assert "check: smc on 4 s" in err and ": ok" in err
    loaded = load_scenario(scenario)
    assert loaded.duration == 4.0 and float(loaded.payload.masses.max()) == 0.0
    q, v, _ = loaded.reference.table(np.array([0.0, 4.0]))
    np.testing.assert_allclose(v, 0.0, rtol=0, atol=1e-9, err_msg="starts and ends at rest")
    assert (
        main(
            [
                "simulate",
                "--scenario",
                str(scenario),
                "--controller",
                "smc",
                "--out",
                str(tmp_path / "sim"),
            ]
        )
        == 0
    )
    out = tmp_path / "ident"
    code = main(
        [
            "identify",
            str(tmp_path / "sim" / "smc.npz"),
            "--out",
            str(out),
            "--estimator",
            "lmi",
            "--cutoff",
            "20",
            "--holdout",
            "0.25",
        ]
    )
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "reading" in captured.err and "lmi fit of 21 base parameters" in captured.err
    for name in (
        "nominal.toml",
        "model.urdf",
        "report.txt",
        "report.json",
        "holdout_torque.png",
        "parameter_confidence.png",
        "nnsmc-pin.json",
    ):
        assert (out / name).is_file(), name
    report = json.loads((out / "report.json").read_text())
    assert report["consistent"] is True and len(report["holdout_rms"]) == 3
    # The fit holds out-of-sample: its held-out torque error is a small part of the torques.
    tau = np.load(tmp_path / "sim" / "smc.npz")["tau"]
    assert np.all(np.array(report["holdout_rms"]) < 0.05 * np.abs(tau).max(axis=0) + 0.05)
    nominal = read_nominal(out / "nominal.toml")
    truth = InertialParameters.from_robot(load_robot())
    # The best-determined combination, joint 2's first moment with joint 3's mass, within 1 %.
    first_moment = nominal.parameters.bodies[1, 3] + 0.5 * nominal.parameters.bodies[2, 0]
    expected = truth.bodies[1, 3] + 0.5 * truth.bodies[2, 0]
    assert abs(first_moment - expected) < 0.01 * expected, (first_moment, expected)


def test_identify_refuses_a_log_without_torques(tmp_path, capsys):
    np.savez(tmp_path / "q.npz", t=np.arange(10.0), q=np.zeros((10, 3)))
    assert main(["identify", str(tmp_path / "q.npz"), "--out", str(tmp_path / "o")]) == 2
    errors = [x for x in capsys.readouterr().err.splitlines() if x.startswith("nnsmc-pin: error")]
    assert len(errors) == 1 and "q.npz" in errors[0] and "no array tau" in errors[0], errors
