"""The C++ library as a user links it: programs built against the INSTALLED package, run, checked.

``tests/cpp/CMakeLists.txt`` builds ``examples/controller_loop`` (the example a user copies) and
``tests/cpp/allocation_check`` in a temporary folder with ``find_package(nnsmc_pin)`` and
``-Dnnsmc_pin_DIR=$(python -m nnsmc_pin --cmake-dir)`` only, as the example's README says. Then:

* the example runs 1,000 periods of a step exported by ``nnsmc-pin export-step`` against the
  kernel's plant of a run exported by ``nnsmc-pin export-run``, and its last frame equals
  ``simulate(..., mode="sampled", engine="native")``'s last logged row bit for bit; a step that
  faults makes it exit nonzero;
* the allocation check steps every registered law 10^6 periods after 10^4 of warm-up, with both
  rigid-body terms where the generated ones build: 0 heap allocations (malloc, calloc, realloc,
  the aligned ones and operator new all counted) and 0 page faults (getrusage) in the window; its
  probe, which allocates and faults once a period, shows that the counts count.

Skipped, with the reason, only where cmake or a C++ compiler is missing (the dev extras install
cmake and ninja). The build takes about 10-25 s and the allocation check about 25 s on 2 cores.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from nnsmc_pin import cli
from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.exceptions import GeneratedDynamicsError
from nnsmc_pin.realtime import InputGuards, export_step, scenario_step, scenario_step_spec, step_spec
from nnsmc_pin.resources import cmake_dir, include_dir
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.experiment import controller_run

ROOT = Path(__file__).resolve().parents[1]
PROGRAMS = ROOT / "tests" / "cpp"
HEADERS = ROOT / "src" / "cpp" / "nnsmc"
STEPS, WARMUP = 1_000_000, 10_000


def _tool(name: str) -> str | None:
    """The environment's own tool first (the dev extras' cmake and ninja), then the PATH's."""
    local = Path(sys.executable).parent / name
    return str(local) if local.is_file() else shutil.which(name)


CMAKE, NINJA = _tool("cmake"), _tool("ninja")
COMPILER = os.environ.get("CXX") or next(
    (found for name in ("c++", "g++", "clang++") if (found := shutil.which(name))), None
)
needs_a_build = pytest.mark.skipif(
    CMAKE is None or COMPILER is None or not PROGRAMS.is_dir(),
    reason="no cmake (pip install 'nnsmc-pin[dev]' brings it)"
    if CMAKE is None
    else "no C++ compiler (c++, g++ or clang++ on the PATH, or $CXX)"
    if COMPILER is None
    else "not a checkout: tests/cpp and examples/ are missing",
)


def _run(command: list[str], **kwargs) -> subprocess.CompletedProcess:
    done = subprocess.run(command, capture_output=True, text=True, check=False, **kwargs)
    assert done.returncode == 0, (
        f"{' '.join(map(str, command))} exited {done.returncode}:\n"
        f"{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    )
    return done


@pytest.fixture(scope="module")
def programs(tmp_path_factory) -> dict[str, Path]:
    """The two programs, configured and built against the installed package."""
    folder = _run([sys.executable, "-m", "nnsmc_pin", "--cmake-dir"]).stdout.strip()
    build = tmp_path_factory.mktemp("installed-cpp")
    generator = ["-G", "Ninja", f"-DCMAKE_MAKE_PROGRAM={NINJA}"] if NINJA else []
    _run(
        [
            CMAKE,
            "-S",
            str(PROGRAMS),
            "-B",
            str(build),
            *generator,
            "-DCMAKE_BUILD_TYPE=Release",
            f"-DCMAKE_CXX_COMPILER={COMPILER}",
            f"-Dnnsmc_pin_DIR={folder}",
        ]
    )
    _run([CMAKE, "--build", str(build), "--parallel", "2"])
    return {
        "example": build / "controller_loop" / "controller_loop",
        "allocations": build / "allocation_check" / "allocation_check",
    }


def test_the_installed_package_holds_the_library_its_headers_and_its_config():
    assert (cmake_dir() / "nnsmc_pinConfig.cmake").is_file(), cmake_dir()
    assert (cmake_dir() / "nnsmc_pinConfigVersion.cmake").is_file(), cmake_dir()
    assert (cmake_dir().parents[1] / "libnnsmc_kernel.so").is_file(), cmake_dir().parents[1]
    if HEADERS.is_dir():  # every header of the checkout, at the same place under include/nnsmc
        missing = [
            str(header.relative_to(HEADERS))
            for header in HEADERS.rglob("*.hpp")
            if not (include_dir() / "nnsmc" / header.relative_to(HEADERS)).is_file()
        ]
        assert not missing, f"headers not installed: {missing}"


def _numbers(line: str) -> np.ndarray:
    return np.array([float(word) for word in line.split(":", 1)[1].split()])


@needs_a_build
def test_the_example_runs_1000_periods_as_the_native_engine(programs, tmp_path):
    step, run = tmp_path / "nnsmc.step", tmp_path / "paper-exp.run"
    exported = ["--scenario", "paper-exp", "--controller", "nnsmc"]
    assert cli.main(["export-step", *exported, "--out", str(step)]) == 0
    assert cli.main(["export-run", *exported, "--out", str(run)]) == 0
    output = _run([str(programs["example"]), str(step), str(run)], cwd=tmp_path).stdout
    lines = {line.split(":", 1)[0]: line for line in output.splitlines()}
    assert "periods: 1000 of 0.001 s" in output, output
    counters = dict(re.findall(r"(\w+) (\d+)", lines["counters"].split(":", 1)[1]))
    assert counters.pop("steps") == "1000", counters
    assert set(counters.values()) == {"0"}, (
        f"the example's step counted faults or late frames: {counters}"
    )
    error = _numbers(lines["final tracking error q_d - q [rad]"])
    assert error.shape == (3,) and np.abs(error).max() < 0.01, f"the arm does not track: {error} rad"
    result = execute(controller_run(load_scenario("paper-exp"), "nnsmc", duration=1.0), "native")
    np.testing.assert_array_equal(
        _numbers(lines["last q [rad]"]), result.q[-1], err_msg="the example's last q against simulate"
    )
    np.testing.assert_array_equal(
        _numbers(lines["last tau [N m]"]),
        result.tau[-1],
        err_msg="the example's last torque against simulate",
    )


@needs_a_build
def test_the_example_exits_nonzero_when_its_step_faults(programs, tmp_path):
    parts = scenario_step("paper-exp", "smc")
    below_the_start = InputGuards(position_min=-np.pi, position_max=-3.0)  # the arm starts above
    step = export_step(
        step_spec(parts.controller, parts.reference, guards=below_the_start), tmp_path / "s.step"
    )
    run = tmp_path / "r.run"
    assert cli.main(["export-run", "--controller", "smc", "--duration", "0.1", "--out", str(run)]) == 0
    done = subprocess.run(
        [str(programs["example"]), str(step), str(run)], capture_output=True, text=True
    )
    assert done.returncode == 3, (done.returncode, done.stdout, done.stderr)
    assert "period 0 (t = 0 s): the step faulted with status 3" in done.stderr, done.stderr


def _lines(output: str) -> list[dict[str, str]]:
    rows = []
    for line in output.splitlines():
        if line.startswith("file "):
            words = line.split()
            rows.append(dict(zip(words[::2], words[1::2], strict=True)))
    return rows


@pytest.fixture(scope="module")
def step_files(tmp_path_factory) -> tuple[list[Path], str]:
    """Every registered law's step on paper-exp, by each rigid-body terms that build."""
    folder = tmp_path_factory.mktemp("steps")
    files, skipped = [], ""
    for dynamics in ("pinocchio", "generated"):
        try:
            specs = {
                name: scenario_step_spec("paper-exp", name, dynamics=dynamics) for name in CONTROLLERS
            }
        except GeneratedDynamicsError as e:  # no C compiler for the generated code
            skipped = f"generated dynamics not checked: {e}"
            continue
        files += [export_step(spec, folder / f"{name}-{dynamics}.step") for name, spec in specs.items()]
    return files, skipped


@needs_a_build
def test_every_law_steps_without_allocating_or_faulting_a_page(programs, step_files):
    files, skipped = step_files
    output = _run(
        [str(programs["allocations"]), "--warmup", str(WARMUP), "--steps", str(STEPS), *map(str, files)],
        timeout=600,
    ).stdout
    print(output, skipped)
    memory = output.splitlines()[0]
    assert memory.startswith("memory: "), output
    rows = _lines(output)
    assert sorted(row["file"] for row in rows) == sorted(file.name for file in files), output
    assert len(files) in (len(CONTROLLERS), 2 * len(CONTROLLERS)), files
    for row in rows:
        where = f"{row['file']} ({memory})"
        assert row["steps"] == str(STEPS), where
        assert row["faulted"] == "0" and row["checksum_finite"] == "1", f"{where}: {row}"
        counts = {key: row[key] for key in ("allocations", "releases", "minor_faults", "major_faults")}
        assert set(counts.values()) == {"0"}, f"{where}: in the window of {STEPS} steps: {counts}"
        assert row["dynamics"] == row["file"].rsplit("-", 1)[1].removesuffix(".step"), row


@needs_a_build
def test_the_allocation_check_counts_what_it_should(programs, step_files):
    """Its probe allocates, frees and faults one page a period: the counts must see each."""
    files, _ = step_files
    output = _run([str(programs["allocations"]), "--probe", "--steps", "1000", str(files[0])]).stdout
    (row,) = _lines(output)
    assert [row[key] for key in ("allocations", "releases", "minor_faults")] == ["1000"] * 3, output
