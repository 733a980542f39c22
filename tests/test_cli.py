"""The command line, run as a user would: the installed entry point, from another folder."""

from __future__ import annotations

import shutil
import subprocess
import sys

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


@pytest.mark.parametrize("args", [["check-model", "--states", "x"], ["no-such-command"]])
def test_bad_arguments_exit_nonzero(tmp_path, args):
    result = _run(args, tmp_path)
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
