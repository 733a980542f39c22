"""The identification study's mechanics on tiny cases: a few seeds, short runs (issue 27 §2)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.identification import ESTIMATORS
from nnsmc_pin.studies import identification_monte_carlo as study
from nnsmc_pin.studies import identification_runs as runs
from nnsmc_pin.studies import identification_study as whole
from nnsmc_pin.studies.identified_loop import compare_nominals, nominal_models

pytest.importorskip("clarabel")

TINY = runs.IdentificationCase(period=4.0, harmonics=3, periods=1.5, cutoff=10.0)
"""Two seeds of 6 s on the paper arm."""


PRINTED: list[str] = []
"""What the tiny study printed."""


@pytest.fixture(scope="module")
def tiny_study():
    return whole.run_study((3, 4), [TINY], ("paper-exp",), loop_duration=0.5, echo=PRINTED.append)


@pytest.fixture(scope="module")
def tiny(tiny_study):
    return tiny_study.monte_carlo[0]


def test_the_study_prints_its_tables_and_runs_the_loop_on_the_identified_model(tiny_study):
    assert PRINTED[-len(tiny_study.loop.lines()) :] == tiny_study.loop.lines()
    assert all(line in PRINTED for line in tiny_study.monte_carlo[0].lines()), PRINTED
    assert any(line.startswith("  paper-exp: identify 100 % (") for line in PRINTED), PRINTED
    run = tiny_study.loop.run
    rmse = {label: run("paper-exp", "smc", label).rmse for label in ("true", "identified")}
    prior = run("paper-exp", "smc", "prior -30%").rmse
    # Identified from 6 s of noisy data: not the true model, and far better than the 30 % prior (in
    # the first 0.5 s, before the payload, the model error is all the error there is).
    assert not np.array_equal(rmse["identified"], rmse["true"])
    assert np.all(rmse["true"] < prior) and np.all(rmse["identified"] < 0.2 * prior), (rmse, prior)


def test_every_seed_is_scored_by_every_estimator(tiny):
    assert [outcome.seed for outcome in tiny.outcomes] == [3, 4]
    for outcome in tiny.outcomes:
        assert outcome.failed == "", outcome.failed
        assert sorted(outcome.scores) == sorted(ESTIMATORS)
        for name, score in outcome.scores.items():
            # A real fit of noisy data: neither exact nor far off.
            assert 1e-6 < score.error < 0.2, (name, score.error)
            # The held-out error against the measured torque has the noise's floor under it.
            assert score.holdout_true < score.holdout_measured < 1.0, (name, score)
        assert outcome.scores["log_cholesky"].consistent and outcome.scores["lmi"].consistent


def test_the_summary_is_of_the_seeds_scores(tiny):
    for name in ESTIMATORS:
        summary = tiny.summary(name)
        errors = [outcome.scores[name].error for outcome in tiny.outcomes]
        assert summary.seeds == 2
        np.testing.assert_allclose(summary.median, np.median(errors), err_msg=name)
        assert min(errors) <= summary.median <= summary.p95 <= max(errors), (name, errors)
        share = np.mean([outcome.scores[name].consistent for outcome in tiny.outcomes])
        assert summary.consistent == share, name
    table = "\n".join(tiny.lines())
    assert all(f"| `{name}` |" in table for name in ESTIMATORS), table
    assert f"{tiny.base.rank} base parameters" in table, table


def test_the_truth_is_the_true_robots_base_parameters(tiny):
    robot = load_robot("manipulator_3dof")
    scenario = load_scenario("paper-exp")
    truth = study.true_parameters(robot, scenario, friction=True)
    np.testing.assert_array_equal(tiny.truth, truth.vector(), err_msg="the truth is the URDF's")
    inertial = study.inertial_rows(tiny.base)
    assert inertial.sum() == tiny.base.rank - 2 * robot.nv  # every friction coefficient is a base one


def test_the_report_says_what_is_not_identified(tiny):
    friction = next(line for line in tiny.lines() if line.startswith("- friction: "))
    # Joint 1's friction (0.002 N m s/rad, 0.002 N m) is far below the 2 % torque noise.
    assert "joint1.viscous 100 %" in friction and "joint1.coulomb 100 %" in friction, friction


def test_the_bench_excitation_keeps_off_the_cylinder_stops():
    scenario = load_scenario("paper-bench")
    robot = load_robot(scenario.robot)
    arm = runs.excitation_limits(load_scenario("paper-exp"), robot)
    bench = runs.excitation_limits(scenario, robot)
    np.testing.assert_array_equal(bench.lower[:2], arm.lower[:2], err_msg="rotary joints: the URDF's")
    # The cylinder's stops hold joint 3 within 0.253-1.666 rad; the URDF allows 0-1.694 rad.
    assert arm.lower[2] < 0.253 < bench.lower[2] < bench.upper[2] < 1.666, (arm, bench)


def test_the_noise_is_seeded_and_of_the_stated_size(tiny):
    scenario = load_scenario("paper-exp")
    result = runs.run_excitation(TINY, seeds=(0,), design=tiny.design, duration=1.0)[0]
    noise = runs.NoiseModel(torque_noise=0.05)
    first, again, other = (runs.noisy_result(result, noise, seed) for seed in (1, 1, 2))
    np.testing.assert_array_equal(first.tau, again.tau, err_msg="the same seed, the same noise")
    assert not np.array_equal(first.tau, other.tau)
    drawn = (first.tau - result.tau) / np.sqrt(np.mean(result.tau**2, axis=0))
    np.testing.assert_allclose(np.std(drawn, axis=0), 0.05, rtol=0.1, err_msg="std of 1000 draws")
    assert scenario.payload.masses.max() > 0.0  # the scenario has a payload; the excitation has none
    assert np.all(result.payload_mass == 0.0)


def test_the_bench_gets_pressure_noise_not_torque_noise(tiny):
    bench = dataclasses.replace(TINY, scenario="paper-bench")
    result = runs.run_excitation(bench, seeds=(0,), design=tiny.design, duration=0.2)[0]
    noisy = runs.noisy_result(result, bench.noise, 5)
    np.testing.assert_array_equal(noisy.tau, result.tau, err_msg="the bench's torque is not noised")
    gap = noisy.signals["p_a"] - result.signals["p_a"]
    np.testing.assert_allclose(np.std(gap), bench.noise.pressure_noise, rtol=0.15, err_msg="p_a noise")


def test_closed_loop_rows_and_ratios():
    scenario = dataclasses.replace(load_scenario("paper-exp"), duration=0.5)
    robot = load_robot(scenario.robot)
    comparison = compare_nominals([scenario], {scenario.name: robot}, ("smc", "slotine_li"))
    labels = list(nominal_models(robot, robot))
    assert labels == ["true", "identified", "prior -30%", "prior +30%"]
    assert len(comparison.runs) == 2 * len(labels)
    # The identified model here is the true robot: the same run, ratio exactly 1.
    np.testing.assert_array_equal(
        comparison.ratio(scenario.name, "smc", "identified"), 1.0, err_msg="identified = true"
    )
    assert not np.allclose(comparison.ratio(scenario.name, "smc", "prior +30%"), 1.0)
    adapted = comparison.run(scenario.name, "slotine_li", "prior -30%").adapted
    assert adapted is not None and adapted.shape == (3,)
    assert comparison.run(scenario.name, "smc", "true").adapted is None
    table = "\n".join(comparison.lines())
    assert table.count("`smc`") == len(labels) and math.isfinite(comparison.runs[0].rmse[0])
