"""The offline learning-rate tuner: a 2 x 2 grid on 2 s runs, checked against direct runs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nnsmc_pin.controllers.adaptation import GAIN_DEAD_ZONE
from nnsmc_pin.metrics import metrics_rows
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.studies.experiment import run_controller
from nnsmc_pin.sweep import SerialExecutor
from nnsmc_pin.sweep.tuner import (
    DEFAULT_LABEL,
    Candidate,
    candidate_grid,
    gain_grid,
    holdout_scenario,
    tune_gains,
    tune_learning_rates,
)

DURATION = 2.0


def rss_rmse(result) -> float:
    rows = [row for row in metrics_rows([result]) if row.window == "whole"]
    return math.sqrt(sum(row.rmse**2 for row in rows))


@pytest.fixture(scope="module")
def scenarios():
    base = load_scenario("paper-exp")
    train = dataclasses.replace(
        base, payload=PayloadSchedule(np.array([0.0, 1.0]), np.array([0.0, 2.0]))
    )
    return train, holdout_scenario(base, duration=DURATION)


@pytest.fixture(scope="module")
def tuned(scenarios, tmp_path_factory):
    train, holdout = scenarios
    grid = candidate_grid(
        gain_rate_scales=(0.25, 4.0), gain_dead_zones=(GAIN_DEAD_ZONE, 25 * GAIN_DEAD_ZONE)
    )
    out = tmp_path_factory.mktemp("tune")
    return tune_learning_rates(
        train, holdout, grid, train_duration=DURATION, executor=SerialExecutor(), out=out
    ), out


def test_candidate_grid_is_the_product():
    grid = candidate_grid((1.0, 2.0), (0.5,), (1e-7, 1e-6), (1e-6,))
    assert len(grid) == 4 and len({c.label for c in grid}) == 4
    assert grid[1] == Candidate(1.0, 0.5, 1e-6, 1e-6)


def test_tuner_ranks_candidates_by_training_score(tuned):
    result, out = tuned
    scores = [score for _, score in result.candidates]
    assert len(scores) == 4 and scores == sorted(scores)
    assert all(math.isfinite(s) for s in scores)
    assert result.best == result.candidates[0][0]
    # The sweeps are saved: 1 default + 4 candidates on train, default + best held out.
    assert len(list((out / "train" / "runs").glob("*.json"))) == 5
    assert len(list((out / "holdout" / "runs").glob("*.json"))) == 2


def test_tuner_scores_match_direct_simulation(tuned, scenarios):
    result, _ = tuned
    train, holdout = scenarios
    np.testing.assert_allclose(
        result.default_train,
        rss_rmse(run_controller(train, "nnsmc", duration=DURATION)),
        rtol=1e-12,
        err_msg="default NNSMC on the training scenario",
    )
    best = result.best
    rates = dict(best.entry().constructor_gains(holdout.dt, 3))
    tuned_holdout = dataclasses.replace(
        holdout, controllers={"nnsmc": {**holdout.controllers.get("nnsmc", {}), **rates}}
    )
    np.testing.assert_allclose(
        result.best_holdout,
        rss_rmse(run_controller(tuned_holdout, "nnsmc")),
        rtol=1e-12,
        err_msg=f"best candidate {best.label} on the held-out scenario",
    )
    np.testing.assert_allclose(
        result.default_holdout,
        rss_rmse(run_controller(holdout, "nnsmc")),
        rtol=1e-12,
        err_msg="default NNSMC on the held-out scenario",
    )


def test_report_states_both_scenarios(tuned):
    result, _ = tuned
    text = result.report()
    assert "train scenario" in text and "held-out scenario" in text
    assert result.best.label in text
    assert DEFAULT_LABEL not in [c.label for c, _ in result.candidates]


def test_any_controllers_gains_tune_by_the_same_procedure(scenarios):
    """gain_grid + tune_gains: the super-twisting SMC's k1, k2 ranked on train, checked held out,
    each score that of a direct run with those gains."""
    train, holdout = scenarios
    grid = gain_grid("super_twisting", k1=(2.0, 10.0), k2=(22.0, 500.0))
    assert [c.label for c in grid][:2] == [
        "super_twisting[k1=2/k2=22]",
        "super_twisting[k1=2/k2=500]",
    ]
    result = tune_gains(train, holdout, grid, train_duration=DURATION, executor=SerialExecutor())
    scores = [score for _, score in result.candidates]
    assert scores == sorted(scores) and len(scores) == 4
    best = result.best
    tuned_train = dataclasses.replace(train, controllers={"super_twisting": dict(best.gains)})
    direct = run_controller(tuned_train, "super_twisting", duration=DURATION)
    np.testing.assert_allclose(result.best_train, rss_rmse(direct), rtol=1e-12, err_msg=best.label)
    default = run_controller(holdout, "super_twisting")
    np.testing.assert_allclose(
        result.default_holdout,
        rss_rmse(default),
        rtol=1e-12,
        err_msg="default held-out score against a direct run",
    )
    assert "super_twisting" in result.report() and best.label in result.report()
    with pytest.raises(ValueError, match="one controller at a time"):
        tune_gains(train, holdout, [*grid, Candidate()], executor=SerialExecutor())
