"""Bad inputs, as a new user would try them: each is refused clearly, before anything is written.

Every case expects either one of our exceptions (an :class:`NnsmcError` subclass) from the Python
API, or, from the command line, exit code 2 with ONE line on standard error that starts with
``nnsmc-pin: error:``, and the folder it would write to absent or unchanged.

Sections:
    1. Command line: argument types and names, refused while parsing.
    2. Command line: output paths (file vs folder, permission, size of the logs).
    3. Command line: overwriting another command's results.
    4. Python API.
    5. Ctrl-C and ``kill -9`` (subprocesses).
    6. Scenario files and sweep specs (added with the schema validation).
    7. Metric windows too short for metrics, table files, encodings, log sizes of the Python API,
       controllers' state shapes, and animate's frame cap (issue 19).

The command line runs in-process (``nnsmc_pin.cli.main``), except in section 5.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from nnsmc_pin.cli import main
from nnsmc_pin.exceptions import (
    ConfigurationError,
    LogSizeError,
    NnsmcError,
    OutputPathError,
    RobotSourceError,
    SchemaError,
    StateError,
)
from nnsmc_pin.outputs import MANIFEST, check_log_size, check_output_dir, estimate_log_bytes
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.sweep.loading import load_sweep_spec

PREFIX = "nnsmc-pin: error:"


def snapshot(root: Path) -> dict[str, str]:
    """Every file and folder under ``root``, with a hash of each file's content."""
    if not root.exists():
        return {}
    if root.is_file():
        return {".": hashlib.sha1(root.read_bytes()).hexdigest()}
    tree = {}
    for path in sorted(root.rglob("*")):
        key = str(path.relative_to(root))
        tree[key] = "dir" if path.is_dir() else hashlib.sha1(path.read_bytes()).hexdigest()
    return tree


def refused(capsys, args: list[str], root: Path, *needles: str) -> str:
    """Run the command line on ``args``; check exit 2, one error line, ``root`` untouched."""
    before = snapshot(root)
    code = main([str(arg) for arg in args])
    err = capsys.readouterr().err
    assert code == 2, f"exit {code}, stderr: {err!r}"
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"not one line: {err!r}"
    assert lines[0].startswith(PREFIX), lines[0]
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], f"{needle!r} not in {lines[0]!r}"
    assert snapshot(root) == before, "something was written"
    return lines[0]


@pytest.fixture
def work(tmp_path, monkeypatch):
    """An empty current folder, so that default outputs (results/, animation.html) land in it."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


# --- 1. command line: argument types and names --------------------------------------------------

PARSE_ERRORS = [
    (["check-model", "--states", "0"], "--states", "whole number >= 1"),
    (["check-model", "--states", "-3"], "--states", "got '-3'"),
    (["check-model", "--states", "x"], "--states", "got 'x'"),
    (["check-model", "--states", "2.5"], "--states", "whole number"),
    (["check-model", "--seed", "-1"], "--seed", "whole number >= 0"),
    (["simulate", "--controller", "smc", "--duration", "abc"], "--duration", "positive number"),
    (["simulate", "--controller", "smc", "--duration", "0"], "--duration", "got '0'"),
    (["simulate", "--controller", "smc", "--duration", "-1"], "--duration", "got '-1'"),
    (["simulate", "--controller", "smc", "--duration", "nan"], "--duration", "got 'nan'"),
    (["simulate", "--controller", "smc", "--duration", "inf"], "--duration", "got 'inf'"),
    (["compare", "--duration", "-2"], "--duration", "seconds"),
    (["animate", "--duration", "0"], "--duration", "seconds"),
    (["animate", "--fps", "0"], "--fps", "positive number"),
    (["animate", "--fps", "-5"], "--fps", "got '-5'"),
    (["animate", "--screenshot-time", "-1"], "--screenshot-time", ">= 0"),
    (["sweep", "sweep-paper", "--out", "s", "--workers", "0"], "--workers", "whole number >= 1"),
    (["sweep", "sweep-paper", "--out", "s", "--workers", "-2"], "--workers", "got '-2'"),
    (["sweep", "sweep-paper", "--out", "s", "--workers", "two"], "--workers", "got 'two'"),
    (["sweep", "sweep-paper"], "required", "--out"),
    (["simulate", "--controller", "lqr"], "invalid choice: 'lqr'", "simulate --help"),
    (["simulate"], "required", "--controller"),
    (["simulate", "--controller", "pd", "--engine", "warp"], "--engine", "invalid choice"),
    (["compare", "--controllers"], "--controllers", "expected at least one"),
    (["compare", "--robot", "robots/arm"], "--robot", "ending in .urdf"),
    (["compare", "--robot", "missing.urdf"], "--robot", "no URDF file at 'missing.urdf'"),
    (["compare", "--robot", ""], "--robot", "neither a robot name"),
    (["no-such-command"], "invalid choice", "no-such-command"),
    ([], "required", "command"),
    (["compare", "--no-such-flag"], "unrecognized arguments", "--no-such-flag"),
]


@pytest.mark.parametrize(
    ("args", "first", "second"), PARSE_ERRORS, ids=[" ".join(c[0]) or "nothing" for c in PARSE_ERRORS]
)
def test_bad_arguments_are_one_line_before_anything_runs(capsys, work, args, first, second):
    refused(capsys, args, work, first, second)


def test_compare_robot_named_like_an_existing_folder_is_the_robot(capsys, work, monkeypatch):
    # `compare --robot ur5 --out ur5` took the folder ur5 for a URDF file; now ur5 is the robot.
    (work / "ur5").mkdir()
    from nnsmc_pin.commands import experiments

    seen = {}

    def fake_run(args, scenario, names, out, figures=(), saved=None):
        seen.update(robot=scenario.robot, out=out)
        raise KeyboardInterrupt  # stop before simulating

    monkeypatch.setattr(experiments, "run_and_save", fake_run)
    assert main(["compare", "--robot", "ur5", "--out", "ur5"]) == 130
    assert seen == {"robot": "ur5", "out": Path("ur5")}
    assert "nothing was written to ur5" in capsys.readouterr().err


# --- 2. command line: output paths --------------------------------------------------------------


@pytest.fixture
def a_file(work):
    path = work / "taken"
    path.write_text("not a folder\n")
    return path


@pytest.mark.parametrize(
    "command",
    [
        ["simulate", "--controller", "pd", "--duration", "0.1"],
        ["compare", "--duration", "0.1"],
        ["sweep", "sweep-paper", "--workers", "1"],
    ],
    ids=["simulate", "compare", "sweep"],
)
def test_out_is_an_existing_file(capsys, a_file, command):
    refused(capsys, [*command, "--out", a_file], a_file.parent, "is an existing file")


@pytest.mark.parametrize("command", ["simulate", "compare"])
def test_out_below_a_file(capsys, a_file, command):
    extra = ["--controller", "pd"] if command == "simulate" else []
    refused(capsys, [command, *extra, "--out", a_file / "sub"], a_file.parent, "is a file, not a folder")


def test_animate_out_is_a_folder(capsys, work):
    (work / "anim").mkdir()
    refused(capsys, ["animate", "--out", "anim"], work, "is a folder, but a file is wanted")


def test_animate_out_is_not_html(capsys, work):
    refused(capsys, ["animate", "--out", "anim.npz"], work, "must end in .html")


def test_animate_screenshot_is_a_folder(capsys, work):
    (work / "shots").mkdir()
    refused(capsys, ["animate", "--screenshot", "shots"], work, "--screenshot", "is a folder")


@pytest.mark.skipif(not Path("/sys").is_dir(), reason="needs a /sys, where no one may write")
@pytest.mark.parametrize("command", [["compare"], ["simulate", "--controller", "pd"]])
def test_out_where_no_one_may_write(capsys, work, command):
    refused(capsys, [*command, "--out", "/sys/nnsmc-pin-out"], work, "no permission to write")


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root may write anywhere")
def test_out_in_a_read_only_folder(capsys, work):
    locked = work / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        refused(capsys, ["compare", "--out", locked / "out"], work, "no permission to write")
    finally:
        locked.chmod(0o700)


@pytest.mark.parametrize(
    "command",
    [
        ["simulate", "--controller", "nnsmc", "--out", "res"],
        ["compare", "--out", "res"],
        ["animate", "--out", "res/anim.html"],
    ],
    ids=["simulate", "compare", "animate"],
)
def test_duration_whose_logs_do_not_fit(capsys, work, command):
    line = refused(capsys, [*command, "--duration", "1e7"], work, "would take", "GiB")
    assert "--duration" in line


def test_sweep_whose_runs_in_flight_do_not_fit(capsys, work):
    spec = work / "long.toml"
    spec.write_text(
        'name = "long"\nscenario = "paper-exp"\nduration = 1e7\ncontrollers = ["pd"]\n'
        "[grid]\npayload_mass = [0.0]\npayload_step_time = [1.0]\n"
    )
    refused(capsys, ["sweep", spec, "--out", "sw", "--workers", "1"], work, "runs in flight", "GiB")


def test_logs_larger_than_the_free_disk(capsys, work, monkeypatch):
    import shutil

    from nnsmc_pin import outputs

    monkeypatch.setattr(outputs.shutil, "disk_usage", lambda path: shutil._ntuple_diskusage(1, 1, 1))
    refused(capsys, ["compare", "--duration", "1", "--out", "res"], work, "free on the disk")


# --- 3. command line: overwriting another command's results -----------------------------------


def manifest_folder(root: Path, command: str, controllers=("nnsmc",), files=()) -> Path:
    root.mkdir(parents=True)
    (root / MANIFEST).write_text(json.dumps({"command": command, "controllers": list(controllers)}))
    for name in files:
        (root / name).write_text("results\n")
    return root


def test_simulate_into_compare_results(capsys, work):
    out = manifest_folder(work / "results", "compare", ["pd", "nnsmc"], ["nnsmc.npz", "metrics.csv"])
    refused(
        capsys,
        ["simulate", "--controller", "nnsmc", "--out", out],
        work,
        "`nnsmc-pin compare`",
        "--force",
    )


def test_compare_into_simulate_results(capsys, work):
    out = manifest_folder(work / "results", "simulate", ["pd"], ["pd.npz", "metrics.csv"])
    refused(capsys, ["compare", "--out", out], work, "simulate --controller pd", "another --out")


def test_simulate_into_another_controllers_folder(capsys, work):
    out = manifest_folder(work / "results" / "simulate-nnsmc", "simulate", ["nnsmc"])
    refused(capsys, ["simulate", "--controller", "pd", "--out", out], work, "--controller nnsmc")


def test_compare_into_a_sweep(capsys, work):
    out = manifest_folder(work / "sweep", "sweep", [])
    refused(capsys, ["compare", "--out", out], work, "`nnsmc-pin sweep`")


def test_sweep_into_compare_results(capsys, work):
    out = manifest_folder(work / "results", "compare", ["pd"])
    refused(capsys, ["sweep", "sweep-paper", "--out", out, "--workers", "1"], work, "compare")


@pytest.mark.parametrize("existing", ["pd.npz", "metrics.csv", "fig05_payload.png"])
def test_compare_over_files_without_manifest(capsys, work, existing):
    (work / "old").mkdir()
    (work / "old" / existing).write_text("someone's results\n")
    refused(capsys, ["compare", "--out", "old"], work, existing, "no nnsmc-pin.json")


def test_simulate_over_an_unreadable_manifest(capsys, work):
    (work / "res").mkdir()
    (work / "res" / MANIFEST).write_text("{not json")
    refused(capsys, ["simulate", "--controller", "pd", "--out", "res"], work, "unreadable manifest")


def test_simulate_default_folder_is_its_own(capsys, work):
    # compare's default folder `results` holds compare's results; simulate's default is apart.
    manifest_folder(work / "results", "compare", ["pd", "pdg", "smc", "nnsmc"], ["nnsmc.npz"])
    refused(capsys, ["simulate", "--controller", "nnsmc", "--duration", "1e7"], work, "GiB")


# --- 4. Python API ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "source",
    [123, 1.5, ["ur5"], b"ur5", Path("ur5"), "robots/arm", "", "   "],
    ids=["int", "float", "list", "bytes", "Path-without-suffix", "folder-path", "empty", "blank"],
)
def test_load_robot_refuses_what_is_neither_name_nor_urdf(source):
    from nnsmc_pin import load_robot

    with pytest.raises(RobotSourceError) as info:
        load_robot(source)
    assert isinstance(info.value, NnsmcError)


def test_load_robot_type_error_is_a_type_error():
    from nnsmc_pin import load_robot

    with pytest.raises(TypeError, match="got 123 of type int"):
        load_robot(123)


def test_load_robot_name_wins_over_a_folder_of_that_name(work):
    pytest.importorskip("example_robot_data")
    from nnsmc_pin import load_robot

    (work / "ur5").mkdir()
    assert load_robot("ur5").nv == 6


@pytest.mark.parametrize(
    "value",
    [1 + 2j, [0.0, 1j, 0.0], np.array([1.0, 2.0, 3.0], dtype=complex), ["1", "2", "3"], "abc"],
    ids=["complex-scalar", "complex-list", "complex-zero-imag", "strings", "text"],
)
def test_finite_array_refuses_what_is_not_real(value):
    from nnsmc_pin.validation import finite_array

    with pytest.raises(StateError, match="real number"):
        finite_array(value, "q")


def test_robot_refuses_a_complex_q(robot):
    with pytest.raises(StateError, match="complex"):
        robot.gravity(np.array([0.0, 0.5j, 0.0]))


@pytest.fixture
def short_result():
    from nnsmc_pin.simulation.result import SimulationResult

    t = np.arange(3) * 0.01
    zeros = np.zeros((3, 3))
    return SimulationResult(t, zeros, zeros, zeros, zeros, zeros, np.zeros(3), controller="pd")


def test_save_npz_to_a_folder(tmp_path, short_result):
    (tmp_path / "run.npz").mkdir()
    with pytest.raises(OutputPathError, match="is a folder"):
        short_result.save_npz(tmp_path / "run.npz")


def test_save_npz_into_a_missing_folder(tmp_path, short_result):
    with pytest.raises(OutputPathError, match="Create the folder"):
        short_result.save_npz(tmp_path / "missing" / "run.npz")
    assert not (tmp_path / "missing").exists()


@pytest.mark.parametrize(("name", "written"), [("run", "run.npz"), ("run.v1", "run.v1.npz")])
def test_save_npz_returns_the_path_numpy_wrote(tmp_path, short_result, name, written):
    path = short_result.save_npz(tmp_path / name)
    assert path == tmp_path / written and path.is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == [written]


@pytest.mark.parametrize(
    "options",
    [{"workers": 0}, {"workers": -1}, {"workers": 1.5}, {"workers": True}, {"max_pending": 0}],
    ids=["workers-0", "workers-negative", "workers-float", "workers-bool", "max_pending-0"],
)
def test_run_sweep_refuses_bad_pool_options(tmp_path, options):
    from nnsmc_pin.sweep import make_sweep, run_sweep

    spec = make_sweep(
        "paper-exp", ["pd"], duration=0.1, grid={"payload_mass": [0.0], "payload_step_time": [0.05]}
    )
    with pytest.raises(ConfigurationError, match="must be an integer >= 1"):
        run_sweep(spec, tmp_path / "sweep", **options)
    assert not (tmp_path / "sweep").exists()


def test_local_executor_refuses_zero_workers():
    from nnsmc_pin.sweep.executors import local_executor

    with pytest.raises(ConfigurationError, match="None for all"):
        local_executor(0)


def test_check_output_dir_refuses_a_file(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputPathError, match="is an existing file") as info:
        check_output_dir(tmp_path / "f")
    assert isinstance(info.value, OSError)


def test_log_size_estimate_is_in_the_message():
    estimate = estimate_log_bytes(1e7, 1e-3, 3, 10, 4)
    with pytest.raises(LogSizeError, match="GiB") as info:
        check_log_size(estimate, "4 controllers")
    assert info.value.estimate == estimate


# --- 5. Ctrl-C and kill -9 (subprocesses) -------------------------------------------------------


def _default_sigint() -> None:
    """In the child: Ctrl-C's default, which a shell's ``&`` or ``nohup`` leaves ignored."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _cli(args: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "nnsmc_pin.cli", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a terminal's foreground job
        preexec_fn=_default_sigint,  # however pytest was started, the child hears Ctrl-C
    )


def _wait_for_line(process: subprocess.Popen, start: str, timeout: float = 120.0) -> str:
    deadline = time.monotonic() + timeout
    assert process.stdout is not None
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        if line.startswith(start):
            return line
        if not line and process.poll() is not None:
            break
    raise AssertionError(f"no line starting {start!r}; stderr: {process.stderr.read()}")


def _process_table() -> dict[int, tuple[int, str]]:
    """pid -> (parent pid, state) of every process, from /proc."""
    table = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            table[int(entry.name)] = (int(fields[1]), fields[0])
    return table


def _descendants(pid: int) -> set[int]:
    table = _process_table()
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, (parent, _) in table.items() if parent in frontier} - found
        found |= frontier
    return found


def _workers(pid: int) -> set[int]:
    """Grandchildren of ``pid``: the pool's workers, children of the forkserver."""
    table = _process_table()
    children = {child for child, (parent, _) in table.items() if parent == pid}
    return {child for child, (parent, _) in table.items() if parent in children}


def _wait_for_workers(process: subprocess.Popen, count: int = 2) -> set[int]:
    deadline = time.monotonic() + 60
    while len(_workers(process.pid)) < count and time.monotonic() < deadline:
        assert process.poll() is None, process.stderr.read()
        time.sleep(0.2)
    time.sleep(0.5)
    assert len(_workers(process.pid)) >= count, f"no {count} workers: {_process_table()}"
    return _descendants(process.pid)


def _alive(pids: set[int]) -> set[int]:
    table = _process_table()
    return {pid for pid in pids if pid in table and table[pid][1] != "Z"}


def _alive_after(pids: set[int], seconds: float = 5.0) -> set[int]:
    """The processes of ``pids`` still alive once they are gone, or ``seconds`` have passed."""
    deadline = time.monotonic() + seconds
    while _alive(pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return _alive(pids)


def _slow_sweep(folder: Path) -> Path:
    spec = folder / "slow-sweep.toml"
    spec.write_text(
        'name = "slow"\nscenario = "paper-exp"\nduration = 4.0\ncontrollers = ["pd", "smc", "nnsmc"]\n'
        "[grid]\npayload_mass = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5]\npayload_step_time = [1.0, 2.0]\n"
    )
    return spec


needs_proc = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")


# How each signal reaches a command: Ctrl-C and a closed terminal (SIGHUP) signal the terminal's
# whole process group; a scheduler's SIGTERM (kill PID, systemd, a batch system) the process alone.
STOP_SIGNALS = {
    "Ctrl-C": (signal.SIGINT, os.killpg),
    "SIGTERM": (signal.SIGTERM, os.kill),
    "SIGHUP": (signal.SIGHUP, os.killpg),
}


@needs_proc
@pytest.mark.parametrize("stop", list(STOP_SIGNALS))
def test_a_signal_to_a_sweep_is_one_line_with_the_resume_command(tmp_path, stop):
    # A SIGTERM ended it at once, with multiprocessing's "resource_tracker: There appear to be 5
    # leaked semaphore objects" warning and no line of ours; now every signal takes Ctrl-C's path.
    number, send = STOP_SIGNALS[stop]
    spec = _slow_sweep(tmp_path)
    args = ["sweep", str(spec), "--out", "out", "--workers", "2", "--no-progress", "--no-plots"]
    args += ["--engine", "python"]
    process = _cli(args, tmp_path)
    try:
        _wait_for_line(process, "Sweep slow")
        children = _wait_for_workers(process)
        send(process.pid, number)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 128 + number, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("nnsmc-pin: interrupted:") and "runs are saved in" in lines[0]
    assert f"nnsmc-pin {' '.join(args)}" in lines[0] and "skips the saved runs" in lines[0]
    assert not _alive_after(children), "worker processes outlived the interrupted sweep"


@needs_proc
@pytest.mark.parametrize("stop", list(STOP_SIGNALS))
def test_a_signal_to_compare_is_one_line_and_writes_nothing(tmp_path, stop):
    number, send = STOP_SIGNALS[stop]
    args = ["compare", "--engine", "python", "--controllers", "nnsmc", "--out", "out"]
    process = _cli(args, tmp_path)
    try:
        _wait_for_line(process, "Simulating nnsmc")
        figure_processes = _descendants(process.pid)  # started before the simulation
        time.sleep(0.5)
        send(process.pid, number)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 128 + number, err  # SIGTERM and SIGHUP: killed, no line, before
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("nnsmc-pin: interrupted: nothing was written to out")
    assert not (tmp_path / "out").exists()
    assert figure_processes, "compare starts its figure processes before it simulates"
    assert not _alive(figure_processes), "figure processes outlived the interrupted compare"


@needs_proc
def test_ctrl_c_on_a_native_compare_is_one_line_and_writes_nothing(tmp_path):
    """The kernel hears Ctrl-C during a run (it checks every 32 periods), not after it: a 400 s
    super-twisting run takes tens of seconds, and the command exits 130 at once (0.11-0.15 s
    measured; not asserted, timings are not tests here)."""
    args = ["compare", "--controllers", "super_twisting", "--duration", "400", "--out", "out"]
    process = _cli(args, tmp_path)
    try:
        _wait_for_line(process, "Simulating super_twisting")
        time.sleep(1.0)
        os.killpg(process.pid, signal.SIGINT)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, err  # not -6: no kernel thread outlives the interpreter
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("nnsmc-pin: interrupted: nothing was written to out")
    assert not (tmp_path / "out").exists()


@needs_proc
def test_kill_9_of_a_sweep_leaves_no_worker_behind(tmp_path):
    spec = _slow_sweep(tmp_path)
    args = ["sweep", str(spec), "--out", "out", "--workers", "2", "--no-progress", "--no-plots"]
    process = _cli([*args, "--engine", "python"], tmp_path)
    children: set[int] = set()
    try:
        _wait_for_line(process, "Sweep slow")
        children = _wait_for_workers(process)
        process.kill()  # SIGKILL: no handler, no cleanup in the parent
        process.wait(timeout=10)
        left = _alive_after(children)
    finally:
        if process.poll() is None:
            process.kill()
        for pid in _alive(children):  # do not leak them into the rest of the test session
            os.kill(pid, signal.SIGKILL)
    assert not left, f"orphaned worker processes still alive: {sorted(left)}"


# --- 6. scenario files and sweep specs ----------------------------------------------------------
# Each case is a change to a valid file; each must raise SchemaError (a ConfigurationError) that
# names the offending key, with its line, and write nothing.

BASE_SCENARIO = """\
name = "base"
duration = 0.05
dt = 0.001

[reference]
offset_deg = [0.0, 20.0, 40.0]
amplitude_deg = [30.0, 20.0, 20.0]
period = [5.0, 5.0, 5.0]
phase_deg = [0.0, 90.0, 0.0]

[payload]
times = [0.0, 0.02]
masses = [0.0, 2.0]
"""

SCENARIO_CASES = {
    "misspelled table": ("[frictoin]\nviscous = 0.1\n", "did you mean 'friction'"),
    "misspelled key": ("durration = 3.0\n", "did you mean 'duration'"),
    "table of another tool": ("[model]\nmass_scale = 0.7\n", "unknown table 'model'"),
    "boolean dt": (None, "must be a number"),
    "payload masses as strings": ('[payload]\ntimes = [0.0]\nmasses = ["2"]\n', "masses"),
    "negative payload": ("[payload]\ntimes = [0.0]\nmasses = [-1.0]\n", "masses"),
    "unknown interpolation": ('[payload]\ninterpolation = "cubic"\n', "one of"),
    "payload frame absent": ('[payload]\nframe = "gripper"\n', "gripper"),
    "friction per joint, two of three": ("[friction]\nviscous = [0.1, 0.2]\n", "one entry per joint"),
    "negative friction": ("[friction]\ncoulomb = -0.1\n", ">= 0"),
    "nominal mass scale 0": ("[nominal]\nmass_scale = 0.0\n", "> 0"),
    "nominal misspelled": ("[nominal]\nmass_scal = 0.7\n", "did you mean 'mass_scale'"),
    "torque limit 0": ("[actuators]\ntorque_limit = 0.0\n", "> 0"),
    "unknown controller table": ("[controllers.nnsmcc]\nlambda1 = 1.0\n", "did you mean 'nnsmc'"),
    "unknown gain": ("[controllers.smc]\nrobust_gian = 5.0\n", "did you mean 'robust_gain'"),
    "bad gain value": ("[controllers.smc]\nrobust_gain = -5.0\n", "robust"),
    "gain of another NNSMC configuration": (
        "[controllers.nnsmc_fd]\nstep_fractions = [0.1, 0.1, 0.1, 0.1, 0.1]\n",
        "step_fractions",
    ),
    "bad gain of a configuration": ("[controllers.nnsmc_auto]\nmemory = 0.0\n", "memory"),
    "weight box of the wrong shape": (
        "[controllers.nnsmc.box]\nlower = [[0.0, 0.0, 0.0]]\nupper = [[1.0, 1.0, 1.0]]\n",
        "shape",
    ),
    "integrator misspelled": (
        'mode = "continuous"\n[integrator]\nmethod = "dp45"\nrtoll = 1e-6\n',
        "rtol",
    ),
    "integrator unknown": ('mode = "continuous"\n[integrator]\nmethod = "euler"\n', "one of"),
    "measurement misspelled": ("[measurement]\ncounts_per_revolution = 5000\n", "counts_per_rev"),
    "rate limit in continuous mode": (
        'mode = "continuous"\n[actuators]\nrate_limit = 100.0\n',
        "sampled",
    ),
    "window inverted": ("[metrics.windows]\nlate = [2.0, 1.0]\n", "start < stop"),
    "window after the run": ("[metrics.windows]\nlate = [5.0, 6.0]\n", "after the end of the run"),
    "window named whole": ("[metrics.windows]\nwhole = [0.0, 0.01]\n", "built-in window"),
    "boolean gain": ("[controllers.smc]\nslope = true\n", "not a boolean"),
    "boolean in a gain list": ("[controllers.smc]\nslope = [1.0, true, 1.0]\n", "not a boolean"),
    "empty inertia": ("[payload]\ntimes = [0.0]\nmasses = [1.0]\ninertia = []\n", "not be empty"),
    "huge number": ("[friction]\nviscous = " + "9" * 400 + "\n", "at most 1.8e308"),
    "absurd substeps": ("substeps = 10000000000\n", "<= 100000"),
    "integrator in sampled mode": ('[integrator]\nmethod = "rk4"\nstep = 1e-4\n', "continuous"),
    "substeps in continuous mode": ('mode = "continuous"\nsubsteps = 2\n', "sampled"),
    # issue 26: keys the chosen plant does not read, and keys that ask for unbounded work
    "torque limit on the bench": (
        '[hydraulics]\nparameters = "bench"\n[actuators]\ntorque_limit = 100.0\n',
        "actuators.torque_limit: is read by the torque sources only",
    ),
    "rate limit on the bench": (
        '[hydraulics]\nparameters = "bench"\n[actuators]\nrate_limit = 1000.0\n',
        "hydraulic bench",
    ),
    "measurement in continuous mode": (
        'mode = "continuous"\n[measurement]\ncounts_per_rev = 20000\n',
        "applies to mode = 'sampled' only",
    ),
    "bench substeps without end": (
        "[hydraulics]\nsubsteps = 10000000\n",
        "hydraulics.substeps: substeps = 10000000 RK4 steps per 0.001 s control period: 5e+08 steps",
    ),
}


def _scenario_file(tmp_path, extra, replace=None):
    text = BASE_SCENARIO
    if replace:
        text = text.replace(*replace)
    # Tables given by a case replace the base's table of the same name.
    for header in ("[payload]",):
        if extra and extra.startswith(header):
            text = text[: text.index(header)]
    path = tmp_path / "case.toml"
    path.write_text(extra_top(text, extra), encoding="utf-8")
    return path


def extra_top(text, extra):
    """Top-level keys go before the first table; tables at the end."""
    if not extra:
        return text
    if not extra.lstrip().startswith("[") and "\n[" not in extra:
        head, tail = text.split("\n[", 1)
        return f"{head}\n{extra}\n[{tail}"
    if not extra.lstrip().startswith("["):
        top, tables = extra.split("\n[", 1)
        head, tail = text.split("\n[", 1)
        return f"{head}\n{top}\n[{tail}\n[{tables}"
    return text + "\n" + extra


@pytest.mark.parametrize("case", list(SCENARIO_CASES))
def test_bad_scenario_file_names_the_key(tmp_path, case):
    extra, fragment = SCENARIO_CASES[case]
    replace = ("dt = 0.001", "dt = true") if case == "boolean dt" else None
    path = _scenario_file(tmp_path, extra, replace)
    with pytest.raises(SchemaError) as info:
        load_scenario(path)
    message = str(info.value)
    assert fragment in message, message
    assert str(path) in message and "\n" not in message, message
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml"], "nothing written"


def test_a_key_after_a_multi_line_array_is_located_by_line(tmp_path):
    text = BASE_SCENARIO.split("[reference]")[0] + (
        '[reference]\nkind = "waypoints"\ntimes = [0.0, 1.0]\npositions_deg = [\n'
        "    [0.0, 20.0, 40.0],\n    [1.0, 21.0, 41.0],\n]\nbogus = 1\n"
    )
    path = tmp_path / "rows.toml"
    path.write_text(text)
    with pytest.raises(SchemaError) as info:
        load_scenario(path)
    assert info.value.line == text.splitlines().index("bogus = 1") + 1, str(info.value)


def test_a_misspelled_key_is_located_by_line(tmp_path):
    path = _scenario_file(tmp_path, "durration = 3.0\n")
    with pytest.raises(SchemaError) as info:
        load_scenario(path)
    line = path.read_text().splitlines().index("durration = 3.0") + 1
    assert info.value.line == line and f"{path}:{line}:" in str(info.value), str(info.value)


def test_a_waypoint_reference_shorter_than_the_run_is_refused(tmp_path):
    text = BASE_SCENARIO.split("[reference]")[0] + (
        '[reference]\nkind = "waypoints"\ntimes = [0.0, 0.01]\n'
        "positions_deg = [[0.0, 20.0, 40.0], [1.0, 21.0, 41.0]]\n"
    )
    path = tmp_path / "short.toml"
    path.write_text(text)
    with pytest.raises(SchemaError, match="ends at t = 0.01 s"):
        load_scenario(path)


def test_a_reference_table_file_that_is_missing_is_refused(tmp_path):
    text = BASE_SCENARIO.split("[reference]")[0] + '[reference]\nkind = "table"\nfile = "nope.csv"\n'
    path = tmp_path / "table.toml"
    path.write_text(text)
    with pytest.raises(ConfigurationError, match="nope.csv"):
        load_scenario(path)


@pytest.mark.parametrize("bad", [None, 12, 3.5, ["paper-sim"]])
def test_load_scenario_refuses_what_is_not_a_name_or_path(bad):
    with pytest.raises(ConfigurationError, match="bundled name or a TOML path"):
        load_scenario(bad)


BASE_SWEEP = """\
scenario = "paper-exp"
duration = 0.05
controllers = ["pd", "smc"]

[grid]
payload_mass = [0.0, 2.0]
"""

SWEEP_CASES = {
    "unknown axis": ("[grid]\npayload_mas = [1.0]\n", "did you mean 'payload_mass'"),
    "misspelled top key": ("repeat = 2\n", "did you mean 'repeats'"),
    "boolean seed": ("seed = true\n", "integer"),
    "axis of strings": ('[grid]\nmass_scale = ["a"]\n', "mass_scale"),
    "unknown gain": ("[gains.smc]\nrobust_gian = 2.0\n", "did you mean 'robust_gain'"),
    "variant without controller": ("[variants.fast]\ngain_rate_scale = 2.0\n", "controller"),
    "rate scale on smc": ("[gains.smc]\ngain_rate_scale = 2.0\n", "only the nnsmc"),
    "gains for an unlisted label": ("[gains.nnsmc]\nk1 = 1.0\n", "not in controllers"),
    "measurement seed": ("[measurement]\nseed = 3\n", "seed"),
}


@pytest.mark.parametrize("case", list(SWEEP_CASES))
def test_bad_sweep_spec_names_the_key(tmp_path, case):
    extra, fragment = SWEEP_CASES[case]
    text = BASE_SWEEP
    if extra.startswith("[grid]"):
        text = text.split("[grid]")[0]
    if not extra.startswith("["):
        text = extra + text
    else:
        text = text + "\n" + extra
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    with pytest.raises(SchemaError) as info:
        load_sweep_spec(path)
    assert fragment in str(info.value), str(info.value)


def test_sweep_payload_axes_need_a_profile_to_scale(tmp_path):
    scenario = tmp_path / "flat.toml"
    scenario.write_text(BASE_SCENARIO.split("[payload]")[0])
    path = tmp_path / "sweep.toml"
    path.write_text(f'scenario = "{scenario}"\n[grid]\npayload_mass = [1.0]\n')
    with pytest.raises(ConfigurationError, match="carries none"):
        load_sweep_spec(path)


@needs_proc
def test_kill_9_of_a_process_with_a_meshcat_viewer_leaves_no_server_behind(tmp_path):
    pytest.importorskip("meshcat")
    script = (
        "import meshcat, os, time\n"
        "from nnsmc_pin.visualization.meshcat_server import local_viewer\n"
        "viewer = local_viewer(meshcat)\n"
        "print('children', *os.popen(f'pgrep -P {os.getpid()}').read().split(), flush=True)\n"
        "time.sleep(60)\n"
    )
    process = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, start_new_session=True
    )
    servers: set[int] = set()
    try:
        line = process.stdout.readline()  # type: ignore[union-attr]
        assert line.startswith("children"), line
        servers = {int(pid) for pid in line.split()[1:]}
        assert servers, "no meshcat server was started"
        process.kill()
        process.wait(timeout=10)
        left = _alive_after(servers)
    finally:
        if process.poll() is None:
            process.kill()
        for pid in _alive(servers):  # do not leak them into the rest of the test session
            os.kill(pid, signal.SIGKILL)
    assert not left, "the meshcat server outlived its parent's kill -9"


# --- Issue 19 §1: an output folder holds exactly what its manifest says -------------------------


def test_a_rerun_with_fewer_controllers_leaves_no_file_of_the_first_run(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["compare", "--duration", "1", "--out", str(out)]) == 0
    first = json.loads((out / MANIFEST).read_text())["files"]
    assert {"nnsmc.npz", "pdg.npz", "fig09_gains.png", "fig10_slopes.png"} <= set(first)
    assert main(["compare", "--duration", "1", "--controllers", "pd", "smc", "--out", str(out)]) == 0
    second = json.loads((out / MANIFEST).read_text())["files"]
    on_disk = {path.name for path in out.iterdir()} - {MANIFEST}
    assert on_disk == set(second), (on_disk, second)
    assert not {"nnsmc.npz", "pdg.npz", "fig09_gains.png", "fig10_slopes.png"} & on_disk


def test_every_npz_records_the_command_that_wrote_it(tmp_path, capsys):
    from nnsmc_pin.simulation.result import SimulationResult

    out = tmp_path / "out"
    assert main(["simulate", "--controller", "smc", "--duration", "0.5", "--out", str(out)]) == 0
    manifest = SimulationResult.load_npz(out / "smc.npz").manifest
    assert manifest["command"] == "simulate" and manifest["out"] == str(out)
    assert manifest["argv"][:3] == ["simulate", "--controller", "smc"]
    assert manifest["scenario"] == "paper-sim"


def test_a_failed_write_leaves_neither_a_truncated_file_nor_a_temporary(tmp_path, monkeypatch):
    from nnsmc_pin.simulation.result import SimulationResult

    result = SimulationResult.load_npz(_small_result(tmp_path))
    target = tmp_path / "run.npz"
    target.write_bytes(b"the earlier file")

    def fail(file, **arrays):
        Path(file).write_bytes(b"half an archive")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez", fail)
    with pytest.raises(OutputPathError, match="No space left"):
        result.save_npz(target)
    assert target.read_bytes() == b"the earlier file"
    assert sorted(path.name for path in tmp_path.iterdir()) == sorted(["run.npz", "small.npz"])


def _small_result(folder: Path) -> Path:
    from nnsmc_pin import load_robot, simulate
    from nnsmc_pin.controllers.smc import SlidingModeController

    scenario = load_scenario("paper-exp")
    result = simulate(scenario, SlidingModeController(load_robot(), scenario.dt), duration=0.01)
    return result.save_npz(folder / "small.npz")


def test_animate_screenshot_without_chromium_refuses_before_writing(tmp_path, monkeypatch, capsys):
    import nnsmc_pin.visualization.browser as browser

    pytest.importorskip("meshcat")
    monkeypatch.setattr(browser, "find_chromium", lambda: None)
    html = tmp_path / "a.html"
    code = main(
        ["animate", "--duration", "0.5", "--out", str(html), "--screenshot", str(tmp_path / "a.png")]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "needs headless Chromium" in err[0], err
    assert not html.exists() and not list(tmp_path.iterdir())


def test_an_unreachable_dask_scheduler_leaves_no_folder(tmp_path, monkeypatch, capsys):
    pytest.importorskip("distributed")
    import nnsmc_pin.sweep.cli as sweep_cli

    monkeypatch.setattr(sweep_cli, "CONNECT_TIMEOUT", 1.0)
    out = tmp_path / "out"
    code = main(["sweep", "sweep-paper", "--out", str(out), "--dask-scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "Cannot reach the Dask scheduler" in err[0], err
    assert not out.exists()


# --- 7. metrics that refuse to lie, and readers that fail in one line (issue 19) ----------------
# A metric window needs nnsmc_pin.windows.minimum_window_samples(period) logged samples: 100 at the
# paper's 1 ms (0.1 s). A window the user names is refused when it holds fewer (the scenario
# loader, --duration, a sweep's duration); a window the program derives (whole, before, after)
# is reported with NaN metrics and a warning; never a number from a few samples.

LONG_SCENARIO = BASE_SCENARIO.replace("duration = 0.05", "duration = 1.0").replace(
    "times = [0.0, 0.02]", "times = [0.0, 0.5]"
)


def _scenario_text(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("window", "fragments"),
    [
        ("[0.0, 0.05]", ["[0, 0.05] s holds 50 logged sample(s)", "fewer than the 100 (0.1 s)"]),
        ("[0.999, inf]", ["holds 1 logged sample(s)", "[0.999, 1) s"]),
        ("[0.2, 0.2005]", ["holds 1 logged sample(s)", "fewer than the 100"]),  # < one period
        ("[0.2001, 0.2009]", ["holds 0 logged sample(s)"]),  # inside one period: no sample
    ],
    ids=["50-samples", "ends-with-the-run", "shorter-than-a-period", "between-two-samples"],
)
def test_a_window_shorter_than_the_minimum_is_refused_by_the_loader(tmp_path, window, fragments):
    path = _scenario_text(tmp_path, LONG_SCENARIO + f"\n[metrics.windows]\nshort = {window}\n")
    with pytest.raises(SchemaError) as info:
        load_scenario(path)
    message = str(info.value)
    assert info.value.key == "metrics.windows.short", info.value.key
    assert f"{path}:{info.value.line}:" in message and "\n" not in message, message
    for fragment in ["metrics.windows.short", *fragments, "widen it"]:
        assert fragment in message, message


def test_a_window_of_zero_length_is_refused_by_the_loader(tmp_path):
    path = _scenario_text(tmp_path, LONG_SCENARIO + "\n[metrics.windows]\nnone = [0.3, 0.3]\n")
    with pytest.raises(SchemaError, match="start < stop"):
        load_scenario(path)


def test_the_minimum_counts_logged_samples_not_control_periods(tmp_path):
    # 0.5 s is 500 control periods but 50 samples of a 10 ms log: too few.
    text = LONG_SCENARIO.replace("dt = 0.001", "dt = 0.001\nlog_period = 0.01")
    path = _scenario_text(tmp_path, text + "\n[metrics.windows]\nlate = [0.5, inf]\n")
    with pytest.raises(SchemaError, match=r"holds 50 logged sample\(s\).*one every 0.01 s"):
        load_scenario(path)
    fine = _scenario_text(tmp_path, text + "\n[metrics.windows]\nlate = [0.5, inf]\n", "ok.toml")
    fine.write_text(
        text.replace("duration = 1.0", "duration = 2.0") + "\n[metrics.windows]\nlate = [0.5, inf]\n"
    )
    assert load_scenario(fine).windows == {"late": (0.5, math.inf)}


def test_minimum_window_rule():
    from nnsmc_pin.windows import minimum_window_samples, window_samples

    assert minimum_window_samples(1e-3) == 100, "the paper's 1 ms: 100 samples (0.1 s)"
    # A 0.1 ms log: two spans of the 20 ms chattering average (2 x 201 samples) decide.
    assert minimum_window_samples(1e-4) == 402
    assert window_samples(0.0, math.inf, 1.0, 1e-3) == 1000, "samples k dt < duration"
    assert window_samples(0.999, math.inf, 1.0, 1e-3) == 1
    assert window_samples(0.9995, math.inf, 1.0, 1e-3) == 0, "after the last sample"
    assert window_samples(2.0, 3.0, 1.0, 1e-3) == 0


def test_duration_that_cuts_a_scenario_window_short_is_refused(capsys, work):
    path = _scenario_text(work, LONG_SCENARIO + "\n[metrics.windows]\nlate = [0.5, inf]\n")
    line = refused(
        capsys,
        ["simulate", "--scenario", path, "--controller", "pd", "--duration", "0.55", "--out", "o"],
        work,
        "Metric window 'late'",
        "holds 50 logged sample(s)",
        "fewer than the 100",
        "lengthen --duration",
    )
    assert "[0.5, 0.55) s" in line


def test_duration_that_ends_before_a_scenario_window_is_refused(capsys, work):
    path = _scenario_text(work, LONG_SCENARIO + "\n[metrics.windows]\nlate = [0.5, inf]\n")
    refused(
        capsys,
        ["compare", "--scenario", path, "--controllers", "pd", "--duration", "0.3", "--out", "o"],
        work,
        "Metric window 'late'",
        "at or after the end of the run (0.3 s)",
    )


def _metrics_csv(path: Path) -> list[dict[str, str]]:
    import csv

    with path.open() as stream:
        return list(csv.DictReader(stream))


def test_a_payload_ramp_that_ends_after_the_run_reports_an_empty_window(capsys, work):
    # ramp-waypoints' payload ramps over 8-12 s: with --duration 10 the `after` window holds one
    # sample (9.999 s). Before: itae 0, effort 0, chatter nan. Now: NaN and a warning.
    args = ["compare", "--scenario", "ramp-waypoints", "--controllers", "pd", "--duration", "10"]
    assert main([*args, "--out", "res", "--engine", "auto"]) == 0
    out = capsys.readouterr().out
    warning = [line for line in out.splitlines() if line.startswith("warning: pd: window 'after'")]
    assert len(warning) == 1, out
    assert "holds 1 logged sample(s)" in warning[0] and "its metrics are NaN" in warning[0]
    rows = _metrics_csv(work / "res" / "metrics.csv")
    metrics = [name for name in rows[0] if "[" in name]
    by_window = {
        window: [r for r in rows if r["window"] == window] for window in ("whole", "before", "after")
    }
    assert all(math.isnan(float(r[m])) for r in by_window["after"] for m in metrics), by_window["after"]
    assert all(
        math.isfinite(float(r[m])) for w in ("whole", "before") for r in by_window[w] for m in metrics
    )


def _hand_made(samples: int, step: float | None = None):
    from nnsmc_pin.simulation.result import SimulationResult

    t = np.arange(samples) * 1e-3
    error = np.full((samples, 3), 0.01)
    mass = np.zeros(samples) if step is None else np.where(t < step, 0.0, 2.0)
    zeros = np.zeros((samples, 3))
    return SimulationResult(
        t,
        error,
        zeros,
        zeros,
        zeros,
        np.ones((samples, 3)),
        mass,
        controller="pd",
        dt=1e-3,
        log_period=1e-3,
    )


def test_metrics_rows_report_an_empty_window_as_nan_with_a_warning():
    from nnsmc_pin import EmptyWindowWarning
    from nnsmc_pin.metrics import METRICS_COLUMNS, metrics_rows

    result = _hand_made(1000, step=0.95)  # after: 50 samples
    with pytest.warns(
        EmptyWindowWarning, match=r"pd: window 'after' \[0.95, inf\] s holds 50"
    ) as caught:
        rows = metrics_rows([result])
    assert len(caught) == 1 and caught[0].message.window == "after"
    for row in rows:
        values = [getattr(row, name) for name in METRICS_COLUMNS[3:]]
        if row.window == "after":
            assert all(math.isnan(v) for v in values), row
        else:
            assert all(math.isfinite(v) for v in values), row


def test_a_run_shorter_than_the_minimum_has_no_whole_window_metrics():
    from nnsmc_pin import EmptyWindowWarning
    from nnsmc_pin.metrics import metrics_rows, tracking_metrics

    result = _hand_made(50)
    with pytest.warns(EmptyWindowWarning, match="'whole'.*holds 50 logged sample"):
        rows = metrics_rows([result])
    assert all(math.isnan(row.itae) and math.isnan(row.rmse) for row in rows)
    with pytest.raises(ConfigurationError, match=r"holds 50 logged sample\(s\).*fewer than the 100"):
        tracking_metrics(result)


def test_a_sweep_point_with_an_empty_window_is_reported_and_not_ranked(tmp_path):
    from nnsmc_pin.sweep import make_sweep, run_sweep
    from nnsmc_pin.sweep.executors import SerialExecutor
    from nnsmc_pin.sweep.table import controller_summary, read_table, tidy_rows, write_table

    # paper-exp's step at 10 s, moved to 0.15 s of a 0.2 s run: `after` holds 49 samples (the
    # shifted step time is 0.15 + 4e-16 s); at 0.05 s, `before` holds 51.
    spec = make_sweep(
        "paper-exp",
        ["pd"],
        duration=0.2,
        grid={"payload_mass": [1.0], "payload_step_time": [0.05, 0.15]},
    )
    records = run_sweep(spec, tmp_path / "sweep", SerialExecutor()).records
    rows = read_table(write_table(tidy_rows(records), tmp_path / "sweep", parquet=False)[0])
    late = [r for r in rows if r["payload_step_time"] == 0.15]
    early = [r for r in rows if r["payload_step_time"] == 0.05]
    empty_after = [r for r in late if r["window"] == "after"]
    assert empty_after and all(math.isnan(r["value"]) for r in empty_after)
    assert all(
        r["note"].startswith("empty window: [0.15, inf] s holds 49 logged sample(s)")  # t < 0.2 s
        and "fewer than the 100 (0.1 s)" in r["note"]
        for r in empty_after
    ), empty_after[0]["note"]
    empty_before = [r for r in early if r["window"] == "before"]
    assert empty_before and all(r["note"].startswith("empty window:") for r in empty_before)
    defined = [r for r in rows if r["note"] == ""]
    assert defined and all(math.isfinite(r["value"]) for r in defined), "the other windows have values"
    (after,) = controller_summary(records, "rmse", "after")
    assert (after["runs"], after["undefined"]) == (2, 1), after
    assert after["worst_run"].payload_step_time == 0.05, "the empty run is not the worst case"


def test_a_sweep_duration_that_cuts_a_scenario_window_is_refused(tmp_path):
    from nnsmc_pin.sweep import make_sweep

    scenario = _scenario_text(tmp_path, LONG_SCENARIO + "\n[metrics.windows]\nlate = [0.5, inf]\n")
    with pytest.raises(ConfigurationError, match=r"duration: metric window 'late'.*holds 20 logged"):
        make_sweep(
            scenario, ["pd"], duration=0.52, grid={"payload_mass": [1.0], "payload_step_time": [0.5]}
        )
    assert not any(p.name != "case.toml" for p in tmp_path.iterdir()), "nothing written"


# A reference table's file: each message says what is true.


def _table_scenario(folder: Path, file: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    text = BASE_SCENARIO.split("[reference]")[0] + f'[reference]\nkind = "table"\nfile = "{file}"\n'
    return _scenario_text(folder, text, "table.toml")


def test_a_missing_table_is_looked_for_in_the_scenario_folder(capsys, work):
    scenario = _table_scenario(work / "cases", "nope.npz")
    line = refused(
        capsys,
        ["simulate", "--scenario", "cases/table.toml", "--controller", "pd", "--out", "o"],
        work,
        "reference.file: 'nope.npz'",
        f"{work / 'cases' / 'nope.npz'} does not exist",
        f"a relative path is taken from the scenario's folder, {work / 'cases'}",
    )
    assert "working directory" not in line
    with pytest.raises(SchemaError) as info:
        load_scenario(scenario)
    assert info.value.key == "reference.file"


def test_a_table_path_that_is_a_folder_says_so(work):
    (work / "cases" / "tables").mkdir(parents=True)
    with pytest.raises(SchemaError, match="tables is a folder, not a table file") as info:
        load_scenario(_table_scenario(work / "cases", "tables"))
    assert "does not exist" not in str(info.value)
    from nnsmc_pin import ReferenceDataError, load_reference_table

    (work / "dir.csv").mkdir()
    with pytest.raises(ReferenceDataError, match="is a folder, not a .csv or .npz file"):
        load_reference_table(work / "dir.csv")


@pytest.mark.parametrize("case", ["random-bytes", "pickle", "object-array", "cut-short"])
def test_a_corrupt_table_npz_never_suggests_allow_pickle(tmp_path, case):
    import pickle

    folder = tmp_path / "cases"
    folder.mkdir()
    table = folder / "table.npz"
    if case == "random-bytes":
        table.write_bytes(np.random.default_rng(1).bytes(2048))
    elif case == "pickle":
        table.write_bytes(pickle.dumps({"t": [0.0, 1.0]}))
    elif case == "object-array":
        np.savez(table, t=np.array([0.0, None], dtype=object), q_d=np.zeros((2, 3)))
    else:
        np.savez(table, t=np.linspace(0.0, 1.0, 50), q_d=np.zeros((50, 3)))
        table.write_bytes(table.read_bytes()[:300])
    with pytest.raises(SchemaError) as info:
        load_scenario(_table_scenario(folder, "table.npz"))
    message = str(info.value)
    assert "allow_pickle" not in message and "pickle.load" not in message, message
    assert "table.npz" in message and "\n" not in message, message
    expected = {
        "random-bytes": "as a .npz archive: it starts with neither a zip archive's",
        "pickle": "as a .npz archive: it starts with neither a zip archive's",
        "object-array": "holds Python objects",
        "cut-short": "as a .npz archive (BadZipFile",
    }[case]
    assert expected in message, message


def test_a_scenario_path_that_is_a_folder_is_not_said_to_be_missing(capsys, work):
    (work / "mine.toml").mkdir()
    (work / "mine.toml" / "real.toml").write_text(BASE_SCENARIO)
    line = refused(
        capsys,
        ["simulate", "--scenario", "mine.toml", "--controller", "pd", "--out", "o"],
        work,
        "'mine.toml' is a folder, not a scenario file",
        "real.toml",
    )
    assert "does not exist" not in line


def test_a_sweep_spec_path_that_is_a_folder_is_not_said_to_be_missing(work):
    (work / "specs").mkdir()
    with pytest.raises(ConfigurationError, match="specs' is a folder, not a sweep spec"):
        load_sweep_spec(work / "specs")


ENCODINGS = {
    "utf-16": (lambda text: text.encode("utf-16"), "is UTF-16 text", "save it as UTF-8"),
    "utf-32": (lambda text: text.encode("utf-32"), "is UTF-32 text", "save it as UTF-8"),
    "latin-1": (
        lambda text: text.replace('"base"', '"caf\u00e9"').encode("latin-1"),
        "byte 0xe9 at line 1, column 12 is not UTF-8",
        "save it as UTF-8",
    ),
    "binary": (
        lambda text: bytes(range(256)) * 4,
        "is not a text file (a NUL byte at line 1, column 1)",
        "",
    ),
    "nul-inside": (lambda text: text.encode() + b"\0\0", "a NUL byte at line 14, column 1", ""),
}


@pytest.mark.parametrize("encoding", list(ENCODINGS))
def test_a_scenario_file_in_another_encoding_is_one_line(capsys, work, encoding):
    encode, first, second = ENCODINGS[encoding]
    (work / "enc.toml").write_bytes(encode(BASE_SCENARIO))
    refused(
        capsys,
        ["simulate", "--scenario", "enc.toml", "--controller", "pd", "--out", "o"],
        work,
        first,
        second,
    )


def test_a_scenario_file_with_a_utf8_byte_order_mark_loads(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_text(BASE_SCENARIO, encoding="utf-8-sig")
    assert load_scenario(path).duration == 0.05


def test_a_sweep_spec_in_utf16_is_one_line(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_bytes(BASE_SWEEP.encode("utf-16"))
    with pytest.raises(ConfigurationError, match="is UTF-16 text.*a sweep spec is UTF-8"):
        load_sweep_spec(path)


# The Python API's log-size check, the controllers' shape check, and animate's frame cap.


@pytest.mark.parametrize("engine", ["python", "native", "auto"])
def test_simulate_refuses_logs_that_do_not_fit_in_memory(engine):
    from nnsmc_pin import simulate
    from nnsmc_pin.controllers.registry import make_controller
    from nnsmc_pin.model.robot import load_robot
    from nnsmc_pin.simulation import native

    if engine == "native" and not native.available():
        pytest.skip("the compiled kernel is not built")
    scenario = load_scenario("paper-exp")
    controller = make_controller("nnsmc", load_robot(), scenario.dt)
    start = time.perf_counter()
    with pytest.raises(
        LogSizeError, match=r"1e\+07 s run of 3 joints.*GiB, more than this machine"
    ) as info:
        simulate(scenario, controller, duration=1e7, engine=engine)
    assert time.perf_counter() - start < 5.0, "refused before allocating or simulating"
    assert info.value.estimate > info.value.available
    assert "std::bad_alloc" not in str(info.value) and "report the case" not in str(info.value)


WRONG_STATES = {
    "q too short": ("q", np.zeros(2), "q must have shape (3,)", "got shape (2,)"),
    "q a column": ("q", np.zeros((3, 1)), "q must have shape (3,)", "got shape (3, 1)"),
    "v too long": ("v", np.zeros(4), "v must have shape (3,)", "got shape (4,)"),
    "ref.a too short": ("ref", None, "ref.a must have shape (3,)", "got shape (2,)"),
    "q complex": ("q", np.array([0.0, 1j, 0.0]), "q must be a real number", "complex"),
}


@pytest.mark.parametrize("case", list(WRONG_STATES))
@pytest.mark.parametrize("name", sorted(__import__("nnsmc_pin").CONTROLLERS))
def test_every_controller_refuses_a_wrongly_shaped_state(robot, name, case):
    from nnsmc_pin import ReferenceSample
    from nnsmc_pin.controllers.registry import make_controller

    controller = make_controller(name, robot, 1e-3)
    q = np.array([0.1, 0.3, 0.6])
    args = {"q": q, "v": np.zeros(3), "ref": ReferenceSample(q, np.zeros(3), np.zeros(3))}
    which, value, first, second = WRONG_STATES[case]
    args[which] = value if which != "ref" else ReferenceSample(q, np.zeros(3), np.zeros(2))
    with pytest.raises(StateError) as info:
        controller.torque(0.0, args["q"], args["v"], args["ref"])
    assert first in str(info.value) and second in str(info.value), str(info.value)
    # A list of the right length is a state like any other; update checks tau too.
    tau = controller.torque(
        0.0, [0.1, 0.3, 0.6], np.zeros(3), ReferenceSample(q, np.zeros(3), np.zeros(3))
    )
    assert tau.shape == (3,)
    with pytest.raises(StateError, match=r"tau must have shape \(3,\), .*got shape \(4,\)"):
        controller.update(0.0, q, np.zeros(3), ReferenceSample(q, np.zeros(3), np.zeros(3)), np.zeros(4))


@pytest.mark.parametrize(
    ("extra", "fragments"),
    [
        (
            ["--fps", "1e6"],
            [
                "--fps 1e+06 over 40 s makes 39,999,001 frames",
                "more than the 10,000",
                "use --fps 249.98 or less",
            ],
        ),
        (["--fps", "1e308"], ["makes 1e+300 frames"]),
        (["--fps", "300", "--duration", "40"], ["makes 12,001 frames", "about 36 s to build"]),
    ],
    ids=["1e6", "1e308", "300"],
)
def test_animate_frame_count_is_bounded_before_simulating(capsys, work, extra, fragments):
    refused(capsys, ["animate", *extra, "--out", "a.html"], work, *fragments)


def test_animate_html_larger_than_the_free_disk(capsys, work, monkeypatch):
    import shutil

    from nnsmc_pin.commands import experiments

    monkeypatch.setattr(experiments.shutil, "disk_usage", lambda path: shutil._ntuple_diskusage(1, 1, 1))
    refused(
        capsys,
        ["animate", "--out", "a.html"],
        work,
        "The animation (401 frames of 3 arm(s)",
        "free on the disk",
    )


@needs_proc
def test_animate_fps_1e6_is_refused_at_once_in_a_subprocess(tmp_path):
    process = _cli(["animate", "--fps", "1e6", "--out", "a.html"], tmp_path)
    try:
        out, err = process.communicate(timeout=60)  # before the fix: minutes of building
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 2, err
    assert err.strip().splitlines() == [err.strip()] and "39,999,001 frames" in err, err
    assert "Simulating" not in out and list(tmp_path.iterdir()) == []


def test_animation_size_estimate_matches_a_written_file(tmp_path):
    pytest.importorskip("meshcat")
    from nnsmc_pin.model.robot import load_robot
    from nnsmc_pin.visualization.animation_size import animation_frames, estimate_animation_bytes

    out = tmp_path / "a.html"
    assert (
        main(
            [
                "animate",
                "--duration",
                "2",
                "--fps",
                "50",
                "--controllers",
                "pd",
                "smc",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    frames = animation_frames(2.0 - 1e-3, 50.0)
    size, _ = estimate_animation_bytes(load_robot(), frames, 2)
    np.testing.assert_allclose(
        size,
        out.stat().st_size,
        rtol=0.25,
        err_msg="estimate of the HTML size (meshcat-version dependent)",
    )


def test_a_run_shorter_than_the_minimum_prints_nan_and_a_warning(capsys, work):
    assert main(["simulate", "--scenario", "paper-exp", "--controller", "pd", "--duration", "0.05"]) == 0
    out = capsys.readouterr().out
    assert "warning: pd: window 'whole' [0, inf] s holds 50 logged sample(s)" in out, out
    rows = _metrics_csv(work / "results" / "simulate-pd" / "metrics.csv")
    assert rows and all(math.isnan(float(value)) for r in rows for k, value in r.items() if "[" in k)


def test_a_hydraulic_parameter_file_in_utf16_is_one_line(tmp_path):
    from nnsmc_pin.plant.hydraulics.parameter_file import BUNDLED_PARAMETERS, load_hydraulic_parameters

    path = tmp_path / "bench.toml"
    path.write_bytes(BUNDLED_PARAMETERS.read_text(encoding="utf-8").encode("utf-16"))
    with pytest.raises(ConfigurationError, match="is UTF-16 text.*Pass 'bench'") as info:
        load_hydraulic_parameters(path)
    assert "\n" not in str(info.value)


# --- 8. issue 26: the small faults ---------------------------------------------------------------

SLIDER_URDF = """\
<robot name="slider">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1.0"/><origin xyz="0.1 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="carriage"><inertial><mass value="0.5"/><origin xyz="0 0 0"/>
    <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="swing" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
  <joint name="slide" type="prismatic"><parent link="arm"/><child link="carriage"/>
    <origin xyz="0.2 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="100" velocity="1"/></joint>
</robot>
"""


def _slider_scenario(tmp_path, reference: str) -> Path:
    (tmp_path / "slider.urdf").write_text(SLIDER_URDF)
    path = tmp_path / "slider.toml"
    path.write_text(f'robot = "slider.urdf"\nduration = 0.2\ndt = 0.001\n[reference]\n{reference}')
    return path


def test_a_prismatic_joints_reference_is_in_metres(tmp_path):
    # Before: offset_deg = [10, 0.1] gave the slide 0.1 * pi / 180 = 1.7e-3 m, undocumented.
    scenario = load_scenario(
        _slider_scenario(tmp_path, "offset = [0.5, 0.1]\namplitude = [0.2, 0.05]\nperiod = 2.0\n")
    )
    np.testing.assert_array_equal(scenario.reference.offset, [0.5, 0.1], err_msg="rad, then m")
    np.testing.assert_array_equal(scenario.reference.amplitude, [0.2, 0.05], err_msg="amplitudes")
    revolute = load_scenario(_scenario_file(tmp_path, None))  # an arm of revolute joints: degrees
    np.testing.assert_allclose(
        revolute.reference.offset, np.deg2rad([0.0, 20.0, 40.0]), rtol=1e-15, err_msg="deg -> rad"
    )


@pytest.mark.parametrize(
    ("reference", "fragments"),
    [
        (
            "offset_deg = [10.0, 0.1]\namplitude = 0.0\nperiod = 2.0\n",
            ("reference.offset_deg", "prismatic joint(s) ['slide']", "write `offset` instead"),
        ),
        (
            "offset_deg = 0.0\noffset = 0.0\namplitude = 0.0\nperiod = 2.0\n",
            ("gives both of `offset_deg` and `offset`",),
        ),
        ("amplitude = 0.0\nperiod = 2.0\n", ("gives neither of `offset_deg` and `offset`",)),
        (
            'kind = "waypoints"\ntimes = [0.0, 1.0]\npositions_deg = [[0.0, 0.0], [10.0, 0.1]]\n',
            ("reference.positions_deg", "'slide'"),
        ),
    ],
    ids=["degrees for a slide", "both", "neither", "waypoints in degrees"],
)
def test_a_position_in_degrees_for_a_prismatic_joint_is_refused(tmp_path, reference, fragments):
    with pytest.raises(SchemaError) as info:
        load_scenario(_slider_scenario(tmp_path, reference))
    for fragment in fragments:
        assert fragment in str(info.value), str(info.value)


def test_waypoints_of_a_prismatic_joint_are_in_metres(tmp_path):
    path = _slider_scenario(
        tmp_path, 'kind = "waypoints"\ntimes = [0.0, 1.0]\npositions = [[0.0, 0.0], [0.3, 0.1]]\n'
    )
    scenario = load_scenario(path)
    np.testing.assert_allclose(
        scenario.reference.sampler()(1.0).q, [0.3, 0.1], atol=1e-15, err_msg="last waypoint, rad and m"
    )


def test_a_robot_error_names_the_robot_option(capsys, work, tmp_path):
    # Before: "paper-sim.toml:5: robot: URDF file ... has no movable joint", the bundled file's line.
    empty = tmp_path / "empty.urdf"
    empty.write_text('<robot name="empty"><link name="a"/></robot>')
    line = refused(capsys, ["compare", "--robot", empty, "--out", "out"], work, f"--robot {empty}:")
    assert "paper-sim.toml" not in line and "no movable joint" in line, line


def test_a_robot_that_does_not_fit_the_scenario_names_the_option(capsys, work, tmp_path):
    (tmp_path / "slider.urdf").write_text(SLIDER_URDF)
    line = refused(
        capsys,
        ["compare", "--robot", tmp_path / "slider.urdf", "--scenario", "paper-exp", "--out", "out"],
        work,
        "does not fit scenario 'paper-exp'",
        "one entry per joint of 'slider' (2)",
    )
    assert line.startswith(f"{PREFIX} --robot {tmp_path / 'slider.urdf'}"), line


def test_finger_edu_keeps_its_joints_and_the_panda_its_arm():
    pytest.importorskip("example_robot_data")
    from nnsmc_pin import load_robot

    finger = load_robot("finger_edu")  # every joint's name contains "finger": nv was 0
    assert finger.nv == 3, finger.joint_names
    panda = load_robot("panda")
    assert panda.nv == 7 and not any("finger" in name for name in panda.joint_names)


def test_simulate_refuses_a_controller_name_in_one_line():
    from nnsmc_pin.simulation import simulate

    with pytest.raises(ConfigurationError, match="simulate takes a controller object, got 'pd'"):
        simulate(load_scenario("paper-exp"), "pd", duration=0.01)  # was AttributeError: 'str' ...


@pytest.mark.parametrize(
    ("call", "fragments"),
    [
        # logged every 1000 s, so the logs fit: it was simulated for days
        (
            lambda s: {"duration": 1e6, "log_period": 1000.0},
            ("duration = 1e+06 s at dt = 0.001 s", "1e+09 control periods"),
        ),
        (lambda s: {"substeps": 10**6}, ("substeps", "<= 100000")),
    ],
    ids=["duration", "substeps"],
)
def test_the_api_refuses_unbounded_work(call, fragments):
    from nnsmc_pin.controllers.registry import make_controller
    from nnsmc_pin.simulation import simulate

    scenario = load_scenario("paper-exp")
    controller = make_controller("pd", scenario.nominal_robot(), scenario.dt)
    with pytest.raises(ConfigurationError) as info:
        simulate(scenario, controller, engine="python", **call(scenario))
    for fragment in fragments:
        assert fragment in str(info.value), str(info.value)


def test_a_scenario_duration_of_unbounded_work_is_refused_at_its_line(tmp_path):
    path = _scenario_file(tmp_path, None, ("duration = 0.05", "duration = 1e6"))
    with pytest.raises(SchemaError, match=r"case.toml:2: duration: duration = 1e\+06 s .*1e\+09"):
        load_scenario(path)


def test_a_sweep_of_unbounded_size_is_refused_with_its_estimate(tmp_path):
    from nnsmc_pin.exceptions import WorkTooLargeError
    from nnsmc_pin.sweep import make_sweep, run_sweep

    grid = {
        "payload_mass": list(np.linspace(0.0, 2.0, 1000)),
        "mass_scale": list(np.linspace(0.5, 1.5, 1001)),
        "payload_step_time": [0.1],
    }
    spec = make_sweep("paper-exp", ["pd"], duration=0.2, grid=grid)  # a spec may be looked at
    with pytest.raises(WorkTooLargeError, match=r"1 controllers x 1 repeats x grid .* asks for 1e\+06"):
        run_sweep(spec, tmp_path / "sweep")
    assert not (tmp_path / "sweep").exists()


SWEEP_OF_FAILURES = """\
name = "failing"
scenario = "failing.toml"
duration = 0.2
controllers = ["pd", "smc"]
[grid]
payload_mass = [0.0, 1.0]
payload_step_time = [0.1]
"""


def test_a_sweep_whose_runs_all_failed_exits_non_zero_and_ranks_nothing(capsys, work):
    # dynamics = "generated" with --engine python: every run fails. Before: exit 0, "-> pd".
    text = load_scenario("paper-exp").source.read_text(encoding="utf-8")
    (work / "failing.toml").write_text(
        text.replace('name = "paper-exp"', 'name = "failing"\ndynamics = "generated"'), encoding="utf-8"
    )
    (work / "sweep.toml").write_text(SWEEP_OF_FAILURES)
    args = ["sweep", "sweep.toml", "--out", "out", "--engine", "python", "--workers", "1"]
    code = main([*args, "--no-progress", "--no-plots"])
    out, err = capsys.readouterr()
    assert code == 1, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{PREFIX} all 4 runs failed, so nothing is ranked")
    assert "->" not in out and "Score:" not in out, out
    assert (work / "out" / "table.csv").is_file(), "the table says why each run failed"


def test_a_resumed_sweep_recomputes_the_runs_of_another_version(tmp_path):
    from nnsmc_pin.sweep import make_sweep, run_sweep
    from nnsmc_pin.sweep.executors import SerialExecutor
    from nnsmc_pin.sweep.runner import run_path
    from nnsmc_pin.version import code_fingerprint

    grid = {"payload_mass": [0.0, 1.0], "payload_step_time": [0.1]}
    spec = make_sweep("paper-exp", ["pd"], duration=0.2, grid=grid)
    out = tmp_path / "sweep"
    first = run_sweep(spec, out, SerialExecutor(), announce=None)
    assert first.executed == 2 and {r.code for r in first.records} == {code_fingerprint()}
    old = run_path(out, spec.runs()[0])
    old.write_text(old.read_text().replace(code_fingerprint(), "0.0.9+0123456789abcdef"))
    said: list[str] = []
    again = run_sweep(spec, out, SerialExecutor(), announce=said.append)
    assert again.executed == 1, "the run of the other version is computed again, the other loaded"
    assert said == [
        f"1 saved runs were computed by another version of the code (1 by 0.0.9+0123456789abcdef; "
        f"this is {code_fingerprint()}) and are computed again."
    ]
    assert code_fingerprint() in old.read_text()


def test_a_command_says_what_ran_and_warns_in_one_line(capsys, work, monkeypatch):
    # Before: "Simulated pd in 0.17 s (engine auto)", which says what was asked for, not what ran;
    # and a warning printed as Python's "path:line: RuntimeWarning: ..." with the source line.
    from nnsmc_pin.commands import experiments
    from nnsmc_pin.user_warnings import warn_user

    def warning_comparison(*args, **kwargs):
        warn_user("the generated dynamics do not build; the native engine calls Pinocchio's instead.")
        return original(*args, **kwargs)

    original = experiments.run_comparison
    monkeypatch.setattr(experiments, "run_comparison", warning_comparison)
    args = ["simulate", "--scenario", "paper-exp", "--controller", "pd", "--duration", "0.2"]
    assert main([*args, "--engine", "python", "--out", "out"]) == 0
    out, err = capsys.readouterr()
    assert "(--engine python; pd: python engine, pinocchio dynamics)" in out, out
    assert err.splitlines() == [
        "nnsmc-pin: warning: the generated dynamics do not build; the native engine calls "
        "Pinocchio's instead."
    ], err
    manifest = json.loads((work / "out" / MANIFEST).read_text())
    assert manifest["ran"] == {"pd": "python engine, pinocchio dynamics"}


def test_check_model_refuses_unbounded_states(capsys, work):
    # Before: --states 1000000000 ran for hours with no word.
    refused(capsys, ["check-model", "--states", "1000000000"], work, "asks for 1e+09 random states")
