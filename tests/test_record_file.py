"""Record files (nnsmc_pin.realtime.record_file, src/cpp/nnsmc/realtime/record_file.hpp).

A step's or a run's kernel record written by C++ and read back by C++ must be the same record, field
by field and in what it computes (bit for bit); a file of another build (a field missing or extra,
another version or kind, cut short) must be refused by name; a model whose generated library is
gone must fall back to Pinocchio's algorithms and say so.
"""

from __future__ import annotations

import struct
from dataclasses import replace

import numpy as np
import pytest

from nnsmc_pin import cli
from nnsmc_pin.boundary import to_kernel
from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.exceptions import OutputPathError, RecordFileError
from nnsmc_pin.realtime import (
    export_run,
    export_step,
    load_run_spec,
    load_step_spec,
    record_kind,
    scenario_step_spec,
)
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation import native
from nnsmc_pin.simulation.compiled_kernel import _core
from nnsmc_pin.simulation.kernel_models import ModelParser
from nnsmc_pin.studies.experiment import controller_run

pytestmark = pytest.mark.skipif(not native.available(), reason="the compiled kernel does not import")

DYNAMICS = ("pinocchio", "generated")


def walk(a, b, where: str) -> None:
    """Assert two kernel structs equal field by field, nested structs and models included."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} vs {type(b).__name__}"
    if hasattr(type(a), "fields"):
        for name in type(a).fields:
            walk(getattr(a, name), getattr(b, name), f"{where}.{name}")
    elif isinstance(a, _core.Model):
        assert a.text == b.text, f"{where}: the models' texts differ"
        assert a.generated == b.generated, f"{where}: generated {a.generated} vs {b.generated}"
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=where)
        assert a.shape == b.shape, f"{where}: shape {a.shape} vs {b.shape}"
    elif isinstance(a, list):
        assert len(a) == len(b), f"{where}: {len(a)} vs {len(b)} items"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            walk(x, y, f"{where}[{i}]")
    else:
        assert a == b, f"{where}: {a!r} vs {b!r}"


def torques(native_spec, periods: int = 300) -> np.ndarray:
    """The commands of a compiled step built from ``native_spec`` on a tracked reference."""
    step = _core.ControllerStep(native_spec)
    nv = step.nv
    out, rows = np.zeros(nv), []
    for k in range(periods):
        t = k * 1e-3
        q = 0.3 * np.sin(np.arange(nv) + 2.0 * t)
        v = 0.6 * np.cos(np.arange(nv) + 2.0 * t)
        status = step.step(t, q, v, out)
        assert status == 0, f"period {k}: status {status}"
        rows.append(out.copy())
    return np.array(rows)


@pytest.mark.parametrize("dynamics", DYNAMICS)
@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_a_step_record_reads_back_as_written(name, dynamics, tmp_path):
    spec = scenario_step_spec("paper-exp", name, dynamics=dynamics)
    path = export_step(spec, tmp_path / f"{name}.step")
    assert record_kind(path) == "ControllerStepSpec"
    written = to_kernel(spec, _core, ModelParser(spec.dynamics.value))
    loaded = load_step_spec(path)
    walk(written, loaded, "ControllerStepSpec")
    assert loaded.controller.nominal.generated == (dynamics == "generated")
    np.testing.assert_array_equal(
        torques(loaded), torques(written), err_msg=f"{name}: the loaded step's torques"
    )


@pytest.mark.parametrize("dynamics", DYNAMICS)
@pytest.mark.parametrize("name", ["nnsmc", "slotine_li"])
def test_a_run_record_reads_back_as_written_and_runs_the_same(name, dynamics, tmp_path):
    scenario = replace(load_scenario("paper-exp"), dynamics=dynamics)
    path = export_run(controller_run(scenario, name, duration=0.5), tmp_path / "run.run")
    assert record_kind(path) == "RunSpec"
    written = native.prepare(controller_run(scenario, name, duration=0.5)).native
    loaded = load_run_spec(path)
    walk(written, loaded, "RunSpec")
    (a,), (b,) = _core.simulate_batch([written], 1, None), _core.simulate_batch([loaded], 1, None)
    assert a.status == b.status == _core.FINISHED
    for field in ("q", "v", "tau", "tau_cmd", "gains"):
        np.testing.assert_array_equal(
            getattr(b, field), getattr(a, field), err_msg=f"{name}: {field} of the loaded run"
        )


@pytest.fixture(scope="module")
def step_bytes(tmp_path_factory) -> bytes:
    path = tmp_path_factory.mktemp("record") / "pd.step"
    export_step(scenario_step_spec("paper-exp", "pd", dynamics="pinocchio"), path)
    return path.read_bytes()


def name_bytes(name: str) -> bytes:
    return struct.pack("<I", len(name)) + name.encode()


def rewritten(data: bytes, tmp_path, old: bytes, new: bytes, count_change: int = 0):
    """``data`` with ``old`` replaced by ``new`` once, the root struct's field count changed."""
    assert data.count(old) == 1, old
    data = data.replace(old, new)
    if count_change:
        root = b"S" + name_bytes("ControllerStepSpec")
        at = data.index(root, 8 + 4 + len(name_bytes("ControllerStepSpec"))) + len(root)
        (count,) = struct.unpack_from("<I", data, at)
        data = data[:at] + struct.pack("<I", count + count_change) + data[at + 4 :]
    path = tmp_path / "edited.step"
    path.write_bytes(data)
    return path


def test_a_missing_field_is_refused_by_its_name(step_bytes, tmp_path):
    field = name_bytes("max_missed") + b"l" + struct.pack("<q", 20)
    path = rewritten(step_bytes, tmp_path, field, b"", count_change=-1)
    with pytest.raises(RecordFileError, match=r"ControllerStepSpec: has no field 'max_missed'"):
        load_step_spec(path)


def test_an_extra_field_is_refused_by_its_name(step_bytes, tmp_path):
    field = name_bytes("max_missed") + b"l" + struct.pack("<q", 20)
    extra = field + name_bytes("watchdog") + b"d" + struct.pack("<d", 0.1)
    path = rewritten(step_bytes, tmp_path, field, extra, count_change=1)
    with pytest.raises(
        RecordFileError, match=r"has a field 'watchdog', which ControllerStepSpec does not"
    ):
        load_step_spec(path)


def test_a_renamed_nested_field_is_refused_with_its_path(step_bytes, tmp_path):
    path = rewritten(step_bytes, tmp_path, name_bytes("rate"), name_bytes("rage"))
    with pytest.raises(RecordFileError, match=r"ControllerStepSpec\.limits: has a field 'rage'"):
        load_step_spec(path)


def test_a_value_of_another_type_is_refused(step_bytes, tmp_path):
    path = rewritten(
        step_bytes, tmp_path, name_bytes("max_missed") + b"l", name_bytes("max_missed") + b"d"
    )
    with pytest.raises(RecordFileError, match=r"max_missed: expected a long, found the tag 'd'"):
        load_step_spec(path)


def test_another_version_kind_or_a_cut_file_is_refused(step_bytes, tmp_path):
    newer = tmp_path / "newer.step"
    newer.write_bytes(step_bytes[:8] + struct.pack("<I", 99) + step_bytes[12:])
    with pytest.raises(RecordFileError, match="format version 99, but this build reads version 1"):
        load_step_spec(newer)
    step = tmp_path / "pd.step"
    step.write_bytes(step_bytes)
    with pytest.raises(RecordFileError, match="holds a ControllerStepSpec, not a RunSpec"):
        load_run_spec(step)
    cut = tmp_path / "cut.step"
    cut.write_bytes(step_bytes[:-5])
    with pytest.raises(RecordFileError, match="ends early"):
        load_step_spec(cut)
    longer = tmp_path / "longer.step"
    longer.write_bytes(step_bytes + b"\0")
    with pytest.raises(RecordFileError, match="bytes after its ControllerStepSpec"):
        load_step_spec(longer)
    other = tmp_path / "other.step"
    other.write_bytes(b"PK\x03\x04" + bytes(64))
    with pytest.raises(RecordFileError, match="not a record file"):
        record_kind(other)
    with pytest.raises(RecordFileError, match="cannot open"):
        load_step_spec(tmp_path / "absent.step")


def test_a_lost_generated_library_falls_back_to_pinocchio_and_says_so(tmp_path):
    spec = scenario_step_spec("paper-exp", "nnsmc", dynamics="generated")
    data = export_step(spec, tmp_path / "generated.step").read_bytes()
    written = to_kernel(spec, _core, ModelParser("generated"))
    start = data.index(b".so" + struct.pack("<I", 32))  # the library's path, then its 32-byte key
    path = tmp_path / "moved.step"
    path.write_bytes(data[: start + 1] + b"x" + data[start + 2 :])  # <key>.so -> <key>.xo
    with pytest.warns(RuntimeWarning, match=r"\.xo does not load .* Pinocchio's algorithms"):
        loaded = load_step_spec(path)
    assert not loaded.controller.nominal.generated
    assert loaded.dynamics == _core.RigidBodyTerms.PINOCCHIO
    pinocchio = to_kernel(
        scenario_step_spec("paper-exp", "nnsmc", dynamics="pinocchio"), _core, ModelParser("pinocchio")
    )
    np.testing.assert_array_equal(
        torques(loaded), torques(pinocchio), err_msg="a step whose library is lost is Pinocchio's"
    )
    assert not np.array_equal(torques(written), torques(pinocchio)), "the two dynamics round differently"


def test_the_commands_write_records_of_their_kind(tmp_path, capsys):
    step, run = tmp_path / "nnsmc.step", tmp_path / "paper-exp.run"
    common = ["--scenario", "paper-exp", "--controller", "nnsmc", "--dynamics", "pinocchio"]
    assert cli.main(["export-step", *common, "--out", str(step)]) == 0
    assert cli.main(["export-run", *common, "--duration", "0.5", "--out", str(run)]) == 0
    assert record_kind(step) == "ControllerStepSpec" and record_kind(run) == "RunSpec"
    assert load_run_spec(run).steps == 500
    assert cli.main(["export-step", *common, "--out", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    with pytest.raises(OutputPathError, match="cannot write"):
        export_step(scenario_step_spec("paper-exp", "pd"), tmp_path / "absent" / "pd.step")
