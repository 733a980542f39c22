"""The command line, run as a user would: the installed entry point, from another folder."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile

import pytest


def _run(args, cwd):
    exe = shutil.which("nnsmc-pin")
    command = [exe, *args] if exe else [sys.executable, "-m", "nnsmc_pin.cli", *args]
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=600)


def test_check_model_passes_from_another_folder(tmp_path):
    result = _run(["check-model", "--states", "100"], tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "m22 [wrong expression]" in result.stdout
    assert "All checks passed." in result.stdout
    assert "cond(M) along trajectory (44)" in result.stdout
    assert "is no valid factorization" in result.stdout


@pytest.mark.parametrize("args", [["check-model", "--states", "x"], ["no-such-command"]])
def test_bad_arguments_exit_nonzero(tmp_path, args):
    result = _run(args, tmp_path)
    assert result.returncode != 0
    assert "Traceback" not in result.stderr


def test_simulate_writes_npz_and_metrics(tmp_path):
    import csv

    import numpy as np

    from nnsmc_pin.metrics import METRICS_UNITS

    result = _run(
        [
            "simulate",
            "--scenario",
            "paper-exp",
            "--controller",
            "nnsmc",
            "--duration",
            "1",
            "--out",
            str(tmp_path / "out"),
        ],
        tmp_path,
    )
    assert result.returncode == 0, result.stderr
    with np.load(tmp_path / "out" / "nnsmc.npz") as data:
        for key in ("t", "q", "v", "q_ref", "v_ref", "tau", "lambda1", "lambda2", "k1", "k2", "k3"):
            assert key in data, key
        assert data["q"].shape == (1000, 3)
    with open(tmp_path / "out" / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["controller", "joint", "window"] + [
        f"{name} [{unit}]" for name, unit in METRICS_UNITS.items()
    ]
    # 1 s of paper-exp ends before its payload step at 10 s: one window, one row per joint.
    assert [(row["window"], row["joint"]) for row in rows] == [
        ("whole", "1"),
        ("whole", "2"),
        ("whole", "3"),
    ]
    assert "rmse[deg]" in result.stdout


def test_compare_writes_figures(tmp_path):
    out = tmp_path / "cmp"
    result = _run(
        [
            "compare",
            "--scenario",
            "paper-exp",
            "--duration",
            "1",
            "--controllers",
            "pd",
            "nnsmc",
            "--out",
            str(out),
        ],
        tmp_path,
    )
    assert result.returncode == 0, result.stderr
    figures = [
        "fig05_payload.png",
        "fig06-08_tracking.png",
        "fig06-08_errors.png",
        "fig09_gains.png",
        "fig10_slopes.png",
    ]
    assert sorted(path.name for path in out.iterdir()) == sorted(
        ["pd.npz", "nnsmc.npz", "metrics.csv", "nnsmc-pin.json", *figures]
    )
    for name in figures:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    manifest = json.loads((out / "nnsmc-pin.json").read_text())
    assert manifest["files"] == ["pd.npz", "nnsmc.npz", "metrics.csv", *figures]
    assert f"Wrote figures {', '.join(figures)}" in result.stdout
    with zipfile.ZipFile(out / "nnsmc.npz") as archive:
        assert {info.compress_type for info in archive.infolist()} == {zipfile.ZIP_STORED}


def test_compare_compress_deflates_the_results(tmp_path):
    args = ["compare", "--scenario", "paper-exp", "--duration", "0.05", "--controllers", "pd"]
    result = _run([*args, "--compress", "--out", str(tmp_path / "cmp")], tmp_path)
    assert result.returncode == 0, result.stderr
    with zipfile.ZipFile(tmp_path / "cmp" / "pd.npz") as archive:
        assert {info.compress_type for info in archive.infolist()} == {zipfile.ZIP_DEFLATED}
    # No NNSMC: Figures 9-10 have no data, and are not drawn.
    pngs = sorted(path.name for path in (tmp_path / "cmp").glob("*.png"))
    assert pngs == ["fig05_payload.png", "fig06-08_errors.png", "fig06-08_tracking.png"]


def test_unknown_controller_and_bad_scenario_are_clear_errors(tmp_path):
    result = _run(["simulate", "--controller", "lqr"], tmp_path)
    assert result.returncode == 2 and "invalid choice: 'lqr'" in result.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\nduration = -1\n[reference]\noffset_deg = [0, 0, 0]\n")
    result = _run(["simulate", "--scenario", str(bad), "--controller", "smc"], tmp_path)
    assert result.returncode == 2
    assert "nnsmc-pin: error:" in result.stderr and "Traceback" not in result.stderr


def test_compare_for_a_robot_without_a_bundled_scenario(tmp_path):
    result = _run(["compare", "--robot", "nao", "--out", str(tmp_path)], tmp_path)
    assert result.returncode == 2
    assert "No bundled scenario for robot 'nao'" in result.stderr and "ur5-sim" in result.stderr


def test_simulate_has_its_own_default_folder_and_a_manifest(tmp_path, monkeypatch, capsys):
    import json

    from nnsmc_pin.cli import main

    monkeypatch.chdir(tmp_path)
    args = ["simulate", "--scenario", "paper-exp", "--controller", "pd", "--duration", "0.2"]
    assert main(args) == 0
    out = tmp_path / "results" / "simulate-pd"
    assert sorted(p.name for p in out.iterdir()) == ["metrics.csv", "nnsmc-pin.json", "pd.npz"]
    manifest = json.loads((out / "nnsmc-pin.json").read_text())
    assert manifest["command"] == "simulate" and manifest["controllers"] == ["pd"]
    assert manifest["scenario"] == "paper-exp" and manifest["duration"] == 0.2
    assert manifest["files"] == ["pd.npz", "metrics.csv"] and manifest["argv"] == args
    assert main(args) == 0, "the same command may rewrite its own folder"
    capsys.readouterr()
    compare = ["compare", "--scenario", "paper-exp", "--controllers", "pd", "--duration", "0.2"]
    assert main([*compare, "--out", str(out)]) == 2
    assert "holds the results of `nnsmc-pin simulate --controller pd`" in capsys.readouterr().err
    assert main([*compare, "--out", str(out), "--force"]) == 0
    assert json.loads((out / "nnsmc-pin.json").read_text())["command"] == "compare"
