"""Robustness sweeps: spec parsing, run ids and seeds, execution, resume, Dask, table and CLI."""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from nnsmc_pin.controllers.registry import CONTROLLERS
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.studies.experiment import run_controller
from nnsmc_pin.sweep import (
    AXES,
    HYDRAULIC_AXES,
    METRIC_NAMES,
    TABLE_COLUMNS,
    ControllerEntry,
    RunRecord,
    SerialExecutor,
    SweepRun,
    controller_summary,
    execute_run,
    format_summary,
    load_sweep_spec,
    make_sweep,
    parse_sweep_spec,
    read_table,
    run_scores,
    run_sweep,
    tidy_rows,
    wins_by,
    write_table,
)
from nnsmc_pin.sweep.cli import add_sweep_parser, sweep_main
from nnsmc_pin.sweep.runner import run_path

SRC = Path(__file__).resolve().parents[1] / "src"


def tiny(controllers=("pd", "smc"), duration=1.0, **grid):
    axes = {"payload_mass": [0.0, 2.0], "payload_step_time": [0.5]}
    axes.update(grid)
    return make_sweep("paper-exp", list(controllers), duration=duration, grid=axes)


def comparable(rows):
    """Rows with NaN replaced by a marker, so that equal tables compare equal."""
    return [
        {k: ("nan" if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}
        for row in rows
    ]


class RecordingExecutor(cf.Executor):
    """Runs each task at submission in this thread and records the run ids it executed."""

    def __init__(self):
        self.executed: list[str] = []
        self.tasks: list[tuple[str, int]] = []  # (function name, runs) per task

    def submit(self, fn, /, *args, **kwargs):
        future = cf.Future()
        runs = args[1] if isinstance(args[1], list) else [args[1]]
        self.executed += [run.run_id for run in runs]
        self.tasks.append((fn.__name__, len(runs)))
        future.set_result(fn(*args, **kwargs))
        return future


# --- spec ---------------------------------------------------------------------------------------


def test_bundled_spec_parses_to_its_grid():
    spec = load_sweep_spec("sweep-paper")
    expected = len(spec.controllers) * math.prod(len(spec.grid[a]) for a in AXES) * spec.repeats
    runs = spec.runs()
    # Every registered controller (the paper's four and the baselines) over the 36 grid points.
    assert len(runs) == spec.size == expected == len(CONTROLLERS) * 36
    assert len({run.run_id for run in runs}) == len(runs)
    assert spec.labels == list(CONTROLLERS)
    assert spec.grid["mass_scale"] == (0.7, 1.0, 1.3)


def test_grid_order_and_size():
    spec = tiny(("pd", "pdg", "smc"), mass_scale=[0.8, 1.2], friction_scale=[1.0, 2.0, 3.0])
    runs = spec.runs()
    assert len(runs) == spec.size == 3 * 2 * 2 * 3
    # Controllers outermost, then the axes in AXES order.
    assert [r.controller for r in runs[:12]] == ["pd"] * 12
    assert [r.friction_scale for r in runs[:3]] == [1.0, 2.0, 3.0]
    assert runs[0].point == runs[12].point


BASE = {
    "scenario": "paper-exp",
    "duration": 1.0,
    "controllers": ["pd", "smc"],
    "grid": {"payload_mass": [0.0, 2.0], "payload_step_time": [0.5]},
}


def with_changes(**changes):
    data = json.loads(json.dumps(BASE))
    for dotted, value in changes.items():
        table = data
        *parents, key = dotted.split("__")
        for parent in parents:
            table = table.setdefault(parent, {})
        table[key] = value
    return data


@pytest.mark.parametrize(
    ("data", "key"),
    [
        (with_changes(colour="red"), "colour"),
        (with_changes(grid__payload_masses=[1.0]), "grid.payload_masses"),
        (with_changes(grid__mass_scale=[1.0, -0.5]), "grid.mass_scale"),
        (with_changes(grid__friction_scale=["high"]), "grid.friction_scale"),
        (with_changes(grid__length_scale=[1.0, 1.0]), "grid.length_scale"),
        (with_changes(grid__payload_step_time=[2.0]), "grid.payload_step_time"),
        (with_changes(controllers=["pd", "lqr"]), "controllers"),
        (with_changes(gains__pd={"kp": -1.0}), "gains.pd"),
        (with_changes(gains__nnsmc={"slope_dead_zone": 1e-6}), "gains.nnsmc"),
        (with_changes(measurement={"resolution": 1.0}), "measurement.resolution"),
        (with_changes(repeats=0), "repeats"),
        (
            with_changes(variants__fast={"gain_rate_scale": 2.0}, controllers=["fast"]),
            "variants.fast.controller",
        ),
    ],
)
def test_bad_spec_names_the_key(data, key):
    with pytest.raises(ConfigurationError, match=key.replace(".", r"\.")):
        parse_sweep_spec(data)


def test_noise_needs_a_sampled_scenario():
    data = with_changes(scenario="paper-sim", grid__position_noise=[1e-4], grid__payload_step_time=[0.5])
    with pytest.raises(ConfigurationError, match="continuous"):
        parse_sweep_spec(data)


def test_spec_file_errors_name_the_file(tmp_path):
    path = tmp_path / "broken-sweep.toml"
    path.write_text('scenario = "paper-exp"\nduration = 1.0\n[grid]\nmass_scal = [1.0]\n')
    with pytest.raises(ConfigurationError, match=r"broken-sweep\.toml.*grid\.mass_scal"):
        load_sweep_spec(path)
    with pytest.raises(ConfigurationError, match="sweep-paper"):
        load_sweep_spec("no-such-sweep")


def test_variants_and_rate_scales():
    data = with_changes(
        controllers=["nnsmc", "nnsmc-fast"],
        variants__nnsmc_fast={"controller": "nnsmc", "gain_rate_scale": 3.0, "slope_rate_scale": 0.5},
    )
    data["variants"]["nnsmc-fast"] = data["variants"].pop("nnsmc_fast")
    spec = parse_sweep_spec(data)
    from nnsmc_pin.controllers.adaptation import default_learning_rates

    gains = spec.entry("nnsmc-fast").constructor_gains(spec.scenario.dt, 3)
    default = default_learning_rates(spec.scenario.dt, 3)
    np.testing.assert_allclose(
        gains["learning_rates"][:2],
        0.5 * default[:2],
        rtol=1e-15,
        err_msg="nnsmc-fast slope learning rates: slope_rate_scale 0.5 times the defaults",
    )
    np.testing.assert_allclose(
        gains["learning_rates"][2:],
        3.0 * default[2:],
        rtol=1e-15,
        err_msg="nnsmc-fast gain learning rates: gain_rate_scale 3 times the defaults",
    )
    assert "learning_rates" not in spec.entry("nnsmc").constructor_gains(spec.scenario.dt, 3)


# --- ids and seeds ------------------------------------------------------------------------------


def test_run_ids_are_stable_across_processes():
    ids = [run.run_id for run in load_sweep_spec("sweep-paper").runs()]
    code = (
        "from nnsmc_pin.sweep import load_sweep_spec; "
        "print(' '.join(r.run_id for r in load_sweep_spec('sweep-paper').runs()))"
    )
    other = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONPATH": str(SRC), "PYTHONHASHSEED": "12345", "PATH": os.environ["PATH"]},
    ).stdout.split()
    assert other == ids


def test_run_ids_follow_the_parameters():
    spec = tiny(mass_scale=[1.0, 1.3])
    ids = {run.point + (run.controller,): run.run_id for run in spec.runs()}
    # Adding an axis value keeps the existing runs' ids (so a grown sweep resumes).
    grown = tiny(mass_scale=[1.0, 1.3, 1.6])
    grown_ids = {run.point + (run.controller,): run.run_id for run in grown.runs()}
    assert all(grown_ids[key] == value for key, value in ids.items())
    # A change of the context (duration, gains) changes every id.
    assert not set(ids.values()) & {r.run_id for r in tiny(duration=1.5, mass_scale=[1.0, 1.3]).runs()}
    regained = make_sweep(
        "paper-exp",
        ["pd", ControllerEntry.make("smc", "smc", {"robust_gain": 20.0})],
        duration=1.0,
        grid={"payload_mass": [0.0, 2.0], "payload_step_time": [0.5], "mass_scale": [1.0, 1.3]},
    )
    assert not set(ids.values()) & {r.run_id for r in regained.runs()}


def test_noise_seeds_are_shared_by_controllers_and_differ_by_replicate():
    spec = make_sweep(
        "paper-exp",
        ["pd", "smc"],
        duration=1.0,
        repeats=2,
        seed=7,
        grid={"payload_step_time": [0.5], "position_noise": [0.0, 1e-4]},
    )
    runs = spec.runs()
    seeds = {(r.controller, r.position_noise, r.replicate): r.seed for r in runs}
    assert seeds[("pd", 0.0, 0)] == seeds[("pd", 0.0, 1)] == 0
    assert seeds[("pd", 1e-4, 0)] == seeds[("smc", 1e-4, 0)] != seeds[("pd", 1e-4, 1)]
    other = dataclasses.replace(spec, seed=8)
    assert other.runs()[2].seed != runs[2].seed
    # The seed reaches the encoder model: one seed reproduces a run, another changes it.
    noisy = [r for r in runs if r.controller == "smc" and r.position_noise > 0]
    first, again, second = (
        execute_run(spec, noisy[0]),
        execute_run(spec, noisy[0]),
        execute_run(spec, noisy[1]),
    )
    assert first.metrics == again.metrics
    assert first.metrics != second.metrics


# --- execution ----------------------------------------------------------------------------------


def test_nominal_run_equals_run_controller():
    spec = tiny(("nnsmc",), duration=1.0)
    run = [r for r in spec.runs() if r.payload_mass == 2.0][0]
    record = execute_run(spec, run)
    assert record.status == "ok", record.error
    scenario = dataclasses.replace(
        load_scenario("paper-exp"), payload=PayloadSchedule(np.array([0.0, 0.5]), np.array([0.0, 2.0]))
    )
    result = run_controller(scenario, "nnsmc", duration=1.0)
    from nnsmc_pin.metrics import metrics_rows

    expected = [
        (r.joint, r.window, m, getattr(r, m)) for r in metrics_rows([result]) for m in METRIC_NAMES
    ]
    assert record.metrics == tuple(expected)


def test_model_error_reaches_the_controller_only():
    spec = tiny(("pd", "smc"), mass_scale=[1.0, 1.3], friction_scale=[1.0, 4.0])
    records = [execute_run(spec, run) for run in spec.runs() if run.payload_mass == 2.0]
    by = {(r.run.controller, r.run.mass_scale, r.run.friction_scale): r.metrics for r in records}
    # PD uses no model: a wrong nominal mass cannot change it, friction of the plant does.
    assert by[("pd", 1.0, 1.0)] == by[("pd", 1.3, 1.0)]
    assert by[("pd", 1.0, 1.0)] != by[("pd", 1.0, 4.0)]
    # SMC's computed torque uses the nominal model.
    assert by[("smc", 1.0, 1.0)] != by[("smc", 1.3, 1.0)]


def test_diverged_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    spec = make_sweep(
        "paper-exp",
        ["pd", ControllerEntry.make("smc-hot", "smc", {"robust_gain": 2000.0})],
        duration=1.0,
        grid={"payload_step_time": [0.5]},
    )
    outcome = run_sweep(spec, tmp_path, SerialExecutor())
    pd, hot = outcome.records
    assert pd.status == "ok"
    assert hot.status == "diverged"
    assert "SimulationDivergedError" in hot.error and "diverged at t =" in hot.error
    assert 0.0 < hot.diverged_time < 0.1
    assert run_scores(outcome.records) == [run_scores([pd])[0], math.inf]
    rows = tidy_rows(outcome.records)
    failed = [row for row in rows if row["controller"] == "smc-hot"]
    assert len(failed) == 1 and math.isnan(failed[0]["value"]) and failed[0]["metric"] == ""
    # Saved, so a rerun does not try it again.
    assert run_sweep(spec, tmp_path, SerialExecutor()).executed == 0


def test_failing_run_is_recorded_as_error(tmp_path, monkeypatch):
    spec = tiny(("pd",))
    import nnsmc_pin.sweep.execution as execution

    def broken(spec, run):
        if run.payload_mass == 2.0:
            raise RuntimeError("solver exploded")
        return original(spec, run)

    original = execution.build_run
    monkeypatch.setattr(execution, "build_run", broken)
    records = run_sweep(spec, tmp_path, SerialExecutor()).records
    assert [r.status for r in records] == ["ok", "error"]
    assert records[1].error == "RuntimeError: solver exploded"


# --- nothing is lost ----------------------------------------------------------------------------


def test_interrupted_sweep_resumes_without_running_twice(tmp_path):
    spec = tiny(("pd", "pdg", "smc"), mass_scale=[1.0, 1.2])  # 12 runs
    reference = run_sweep(spec, tmp_path / "reference", SerialExecutor())

    def stop_after_five(record, done, total):
        if done == 5:
            raise KeyboardInterrupt

    first = RecordingExecutor()
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path / "resumed", first, on_run=stop_after_five, max_pending=3, chunk_size=1)
    saved = {path.stem for path in (tmp_path / "resumed" / "runs").glob("*.json")}
    # Every run that was executed was saved (the finished ones in flight too), nothing else.
    assert saved == set(first.executed)
    assert 5 <= len(saved) < spec.size
    assert not list((tmp_path / "resumed" / "runs").glob("*.tmp"))

    second = RecordingExecutor()
    outcome = run_sweep(spec, tmp_path / "resumed", second)
    assert not set(second.executed) & saved
    assert sorted(first.executed + second.executed) == sorted(r.run_id for r in spec.runs())
    assert outcome.executed == spec.size - len(saved)
    assert comparable(tidy_rows(outcome.records)) == comparable(tidy_rows(reference.records))


def test_unreadable_run_file_is_run_again(tmp_path):
    spec = tiny(("pd",))
    run_sweep(spec, tmp_path, SerialExecutor())
    broken = run_path(tmp_path, spec.runs()[1])
    broken.write_text('{"run_id": "truncat')
    again = RecordingExecutor()
    outcome = run_sweep(spec, tmp_path, again)
    assert again.executed == [spec.runs()[1].run_id]
    assert RunRecord.from_json(broken.read_text()) == outcome.records[1]


def test_record_round_trips_exactly(tmp_path):
    spec = tiny(("smc",))
    record = execute_run(spec, spec.runs()[1])
    assert RunRecord.from_json(record.to_json()) == record


# --- executors ----------------------------------------------------------------------------------


def test_process_pool_and_dask_equal_serial(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = make_sweep(
        "paper-exp",
        ["pd", "nnsmc"],
        duration=1.0,
        repeats=1,
        seed=3,
        grid={"payload_mass": [0.0, 3.0], "payload_step_time": [0.5], "position_noise": [0.0, 2e-4]},
    )
    serial = tidy_rows(run_sweep(spec, tmp_path / "serial", SerialExecutor()).records)
    pool = tidy_rows(run_sweep(spec, tmp_path / "pool", workers=2).records)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        executor = client.get_executor(pure=False)
        dask_rows = tidy_rows(run_sweep(spec, tmp_path / "dask", executor).records)
    assert comparable(pool) == comparable(serial)
    assert comparable(dask_rows) == comparable(serial)  # same seeds: bitwise-equal metrics


def assert_same_records(native, python):
    assert [r.run for r in native] == [r.run for r in python]
    for b, s in zip(native, python):
        assert (b.status, b.error, b.diverged_time) == (s.status, s.error, s.diverged_time)
        assert [m[:3] for m in b.metrics] == [m[:3] for m in s.metrics]
        # The kernel follows the Python loop's arithmetic to rounding (tests/test_native.py).
        np.testing.assert_allclose(
            [m[3] for m in b.metrics],
            [m[3] for m in s.metrics],
            rtol=1e-9,
            atol=1e-12,
            err_msg=f"run {b.run}",
        )


def test_native_chunked_sweep_equals_python_sweep(tmp_path):
    spec = make_sweep(
        "paper-exp",
        ["pd", "pdg", "smc", "nnsmc", ControllerEntry.make("smc-hot", "smc", {"robust_gain": 2000.0})],
        duration=1.0,
        grid={"payload_mass": [0.0, 2.0], "payload_step_time": [0.5], "mass_scale": [0.8, 1.0]},
    )
    python = run_sweep(spec, tmp_path / "python", SerialExecutor(), engine="python").records
    recording = RecordingExecutor()
    outcome = run_sweep(spec, tmp_path / "native", recording, chunk_size=3)
    # 20 runs in near-equal chunks of at most 3, in the spec's order.
    assert recording.tasks == [("execute_chunk", 3)] * 6 + [("execute_chunk", 2)]
    assert recording.executed == [run.run_id for run in spec.runs()]
    assert outcome.executed == spec.size
    assert_same_records(outcome.records, python)
    assert {r.status for r in outcome.records if r.run.controller == "smc-hot"} == {"diverged"}
    table, expected = tidy_rows(outcome.records), tidy_rows(python)
    assert [{**row, "value": 0.0} for row in table] == [{**row, "value": 0.0} for row in expected]
    # The same file format: each run file reads back to the record that was returned.
    for record in outcome.records:
        assert RunRecord.from_json(run_path(tmp_path / "native", record.run).read_text()) == record


def test_noisy_sweep_runs_natively_and_equals_python(tmp_path):
    spec = make_sweep(
        "paper-exp",
        ["pd", "nnsmc_fd", "asmc"],
        duration=0.5,
        seed=5,
        grid={"payload_mass": [0.0, 2.0], "payload_step_time": [0.25], "position_noise": [0.0, 2e-4]},
    )
    python = run_sweep(spec, tmp_path / "python", SerialExecutor(), engine="python").records
    outcome = run_sweep(spec, tmp_path / "native", SerialExecutor(), engine="native")
    assert_same_records(outcome.records, python)


def test_sweep_rejects_an_unknown_engine(tmp_path):
    with pytest.raises(ConfigurationError, match="engine must be one of"):
        run_sweep(tiny(("pd",)), tmp_path, SerialExecutor(), engine="fast")


def test_chunked_sweep_resumes_without_running_again(tmp_path):
    spec = tiny(("pd", "smc", "nnsmc"), mass_scale=[1.0, 1.2])
    first = run_sweep(spec, tmp_path, SerialExecutor())
    assert first.executed == spec.size
    assert len(list((tmp_path / "runs").glob("*.json"))) == spec.size
    assert not list((tmp_path / "runs").glob("*.tmp"))
    again = RecordingExecutor()
    outcome = run_sweep(spec, tmp_path, again)
    assert outcome.executed == 0 and again.executed == []
    assert outcome.records == first.records


# --- table and summaries ------------------------------------------------------------------------


def test_table_columns_rows_and_csv_round_trip(tmp_path):
    spec = tiny(("pd", "nnsmc"))
    records = run_sweep(spec, tmp_path, SerialExecutor()).records
    rows = tidy_rows(records)
    # 4 runs x 3 joints x 3 windows (whole, before, after) x 6 metrics.
    assert len(rows) == 4 * 3 * 3 * len(METRIC_NAMES)
    assert all(tuple(row) == TABLE_COLUMNS for row in rows)
    assert {row["window"] for row in rows} == {"whole", "before", "after"}
    assert {row["metric"] for row in rows} == set(METRIC_NAMES)
    paths = write_table(rows, tmp_path)
    header = paths[0].read_text().splitlines()[0].split(",")
    assert tuple(header) == TABLE_COLUMNS
    assert comparable(read_table(paths[0])) == comparable(rows)


def test_summary_wins_and_worst_case(tmp_path):
    spec = tiny(("pd", "smc"))
    records = run_sweep(spec, tmp_path, SerialExecutor()).records
    table = wins_by(records, "payload_mass")
    assert set(table) == {0.0, 2.0}
    # SMC with the exact model tracks far better than PD without gravity compensation.
    for entries in table.values():
        assert entries["smc"][1] == 1.0 and entries["pd"][1] == 0.0
        assert entries["smc"][0] < entries["pd"][0]
    text = format_summary(records)
    assert "By payload_mass" in text and "-> smc" in text
    # A torque-source sweep's summary does not mention the hydraulic factors, all at 1.
    assert "position_noise=0" in text, text
    assert not any(f"{axis}=" in text or f"By {axis}" in text for axis in HYDRAULIC_AXES)


def test_summary_ignores_nan_scores_whatever_the_order():
    """A NaN score (chattering on a window too short for it) neither wins, loses nor poisons a median.

    Before the fix, max(..., key=score) returned whichever item came first next to a NaN, and
    np.median returned NaN.
    """

    def record(controller, mass, value, status="ok"):
        run = SweepRun(controller, mass, 0.5, 1.0, 1.0, 1.0, 0.0, 0, 0, "context")
        metrics = tuple((joint, "whole", "chattering", value) for joint in (1, 2, 3))
        return RunRecord(run, status, metrics=metrics if status == "ok" else ())

    records = [
        record("nnsmc", 0.0, math.nan),
        record("nnsmc", 1.0, 1.0),
        record("nnsmc", 2.0, 3.0),
        record("smc", 0.0, 2.0),
        record("smc", 1.0, 2.0),
        record("smc", 2.0, math.nan, status="diverged"),
    ]
    for order in (records, records[::-1], records[1:] + records[:1]):
        summary = {row["controller"]: row for row in controller_summary(order, "chattering")}
        nnsmc, smc = summary["nnsmc"], summary["smc"]
        assert (nnsmc["runs"], nnsmc["failed"], nnsmc["undefined"]) == (3, 0, 1)
        np.testing.assert_allclose(
            [nnsmc["median"], nnsmc["worst"]],
            [2.0 * math.sqrt(3.0), 3.0 * math.sqrt(3.0)],
            err_msg="median and worst over the two defined scores",
        )
        assert nnsmc["worst_run"].payload_mass == 2.0
        assert (smc["failed"], smc["undefined"], smc["worst"]) == (1, 0, math.inf)
        wins = wins_by(order, "payload_mass", "chattering")
        # At 0 kg only SMC has a score; at 2 kg only NNSMC finished.
        assert wins[0.0]["smc"][1] == 1.0 and wins[0.0]["nnsmc"][1] == 0.0
        assert wins[2.0]["nnsmc"][1] == 1.0
        assert math.isnan(wins[0.0]["nnsmc"][0]), "no defined score at that mass: no median"
        text = format_summary(order, "chattering")
        assert "NaN scores, left out of median, p90, worst and wins (an empty window" in text
        assert "table.csv says why): nnsmc 1." in text


def test_sweep_figures(tmp_path, close_figures):
    from nnsmc_pin.sweep.figures import save_sweep_figures

    spec = tiny(("pd", "smc"))
    records = run_sweep(spec, tmp_path, SerialExecutor()).records
    paths = save_sweep_figures(records, tmp_path)
    assert [p.name for p in paths] == ["sweep_distribution.png", "sweep_worst_case.png"]
    assert all(p.stat().st_size > 5000 for p in paths)


# --- command line -------------------------------------------------------------------------------


def test_cli_end_to_end(tmp_path, capsys):
    spec_path = tmp_path / "tiny-sweep.toml"
    spec_path.write_text(
        'name = "tiny"\nscenario = "paper-exp"\nduration = 1.0\ncontrollers = ["pd", "smc"]\n'
        "[grid]\npayload_mass = [0.0, 2.0]\npayload_step_time = [0.5]\n"
    )
    parser = argparse.ArgumentParser()
    add_sweep_parser(parser.add_subparsers(dest="command"))
    out = tmp_path / "out"
    args = parser.parse_args(
        ["sweep", str(spec_path), "--out", str(out), "--workers", "1", "--no-progress"]
    )
    assert args.run is sweep_main
    assert sweep_main(args) == 0
    printed = capsys.readouterr().out
    assert "4 runs computed" in printed and "By payload_mass" in printed and "-> smc" in printed
    assert (out / "table.csv").is_file() and (out / "sweep_distribution.png").is_file()
    assert len(list((out / "runs").glob("*.json"))) == 4
    assert sweep_main(args) == 0
    assert "0 runs computed" in capsys.readouterr().out


def test_cli_resolves_the_bundled_spec_by_name():
    parser = argparse.ArgumentParser()
    add_sweep_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["sweep", "sweep-paper", "--out", "x", "--dask-scheduler", "tcp://h:1"])
    assert args.dask_scheduler == "tcp://h:1"
    assert load_sweep_spec(args.spec).name == "sweep-paper"


# --- The hydraulic bench's axes (issue 10, section 3) ---


def test_torque_source_runs_keep_their_ids_and_seeds():
    # Values computed on main before the hydraulic axes existed: saved results stay valid. A run's
    # context holds the sweep's controller entries, so these are the ids of the spec's eight
    # controllers of then (adding super_twisting to the bundled spec gave its runs new ids).
    spec = load_sweep_spec("sweep-paper")
    then = dataclasses.replace(spec, controllers=spec.controllers[:8])
    assert [entry.label for entry in then.controllers][-1] == "nnsmc_auto"
    runs = then.runs()
    assert (runs[0].run_id, runs[-1].run_id) == ("75399d4b8320a2c8", "61c2ce759e589960")
    noisy = make_sweep(
        "paper-exp",
        ["smc"],
        duration=1.0,
        grid={"position_noise": [1e-4], "payload_step_time": [0.5]},
        seed=3,
    ).runs()[0]
    assert (noisy.run_id, noisy.seed) == ("9865d311327644bd", 776064809360285085)


@pytest.mark.parametrize(
    ("options", "fragment"),
    [
        ({"mass_scale": [True]}, "grid.mass_scale: values must be a number > 0, got True"),
        ({"friction_scale": ["2"]}, "grid.friction_scale: values must be a number >= 0, got '2'"),
        ({"position_noise": [-1e-4]}, "grid.position_noise: values must be >= 0 [rad], got -0.0001"),
        ({"mass_scale": [1.0, 1.0]}, "grid.mass_scale: values repeat"),
        ({"duration": True}, "duration must be a number > 0 [s], got True"),
        ({"duration": math.inf}, "duration must be a finite number > 0 [s], got inf"),
    ],
)
def test_make_sweep_refuses_booleans_and_bad_values(options, fragment):
    with pytest.raises(ConfigurationError) as info:
        tiny(**options)
    assert fragment in str(info.value), str(info.value)


@pytest.mark.parametrize(
    "axis", ["supply_pressure_scale", "bulk_modulus_scale", "valve_bandwidth_scale"]
)
def test_hydraulic_axes_need_a_hydraulic_scenario(axis):
    with pytest.raises(ConfigurationError, match=rf"{axis} = \[1.0, 2.0\].*paper-bench"):
        tiny(**{axis: [1.0, 2.0]})
    assert {run.run_id for run in tiny(**{axis: [1.0]}).runs()} == {r.run_id for r in tiny().runs()}
    with pytest.raises(ConfigurationError, match=rf"grid.{axis}: values must be > 0"):
        make_sweep("paper-bench", ["smc"], duration=3.0, grid={axis: [0.0, 1.0]})


def test_supply_pressure_stays_above_the_tank():
    scenario = load_scenario("paper-bench")
    bench = scenario.hydraulics
    assert bench is not None
    # A return line at 5 bar: 0.04 x 100 bar supply would fall below it.
    raised = dataclasses.replace(bench, fluid=dataclasses.replace(bench.fluid, tank_pressure=5e5))
    scenario = dataclasses.replace(scenario, hydraulics=raised)
    grid = {"payload_step_time": [1.5], "supply_pressure_scale": [0.04, 1.0]}
    with pytest.raises(ConfigurationError, match=r"supply_pressure_scale: \[0.04\].*tank pressure"):
        make_sweep(scenario, ["smc"], duration=3.0, grid=grid)
    make_sweep(scenario, ["smc"], duration=3.0, grid={**grid, "supply_pressure_scale": [0.06, 1.0]})


def test_bench_sweep_scales_the_plant_and_runs():
    from nnsmc_pin.plant.hydraulics.plant import HydraulicPlant
    from nnsmc_pin.sweep.execution import build_run

    spec = load_sweep_spec("sweep-bench")
    base = spec.scenario.hydraulics
    assert base is not None
    assert spec.labels == ["pdg", "smc", "nnsmc"]
    assert spec.size == 3 * 3 * 3 * 3 == len(spec.runs())
    runs = spec.runs()
    assert len({run.run_id for run in runs}) == len(runs)
    assert len({run.point for run in runs}) == 27
    for run in runs[:27]:
        plant = build_run(spec, run).plant
        assert isinstance(plant, HydraulicPlant)
        bench = plant.parameters
        np.testing.assert_allclose(
            [bench.fluid.supply_pressure, bench.fluid.bulk_modulus, bench.valve.natural_frequency],
            [
                base.fluid.supply_pressure * run.supply_pressure_scale,
                base.fluid.bulk_modulus * run.bulk_modulus_scale,
                base.valve.natural_frequency * run.valve_bandwidth_scale,
            ],
            rtol=1e-15,
            err_msg=f"run {run.parameters()}",
        )
        # What the scales leave alone stays the scenario's.
        assert bench.inner_loop == base.inner_loop and bench.actuators == base.actuators
    # The nominal bench and a degraded one, 0.2 s each, the payload step moved inside the short run.
    short = dataclasses.replace(spec, duration=0.2, grid={**spec.grid, "payload_step_time": (0.1,)})
    picked = [
        next(r for r in short.runs() if r.controller == "smc" and r.point[6:9] == scales)
        for scales in ((1.0, 1.0, 1.0), (0.7, 0.5, 2.0))
    ]
    records = [execute_run(short, run) for run in picked]
    for record in records:
        assert record.status == "ok", record.error
        values = [value for *_, value in record.metrics]
        assert values and all(math.isfinite(v) for v in values), record.metrics
    # Same controller, reference and noise: only the bench differs, and so does the tracking.
    assert records[0].metrics != records[1].metrics
