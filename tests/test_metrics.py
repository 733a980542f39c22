"""Metrics on hand-made signals with known values."""

import csv

import numpy as np
import pytest

from nnsmc_pin import ConfigurationError
from nnsmc_pin.metrics import (
    METRICS_COLUMNS,
    chattering_index,
    effort,
    itae,
    max_abs_error,
    metric_windows,
    metrics_rows,
    over_capacity,
    rmse,
    total_variation,
    tracking_metrics,
    write_metrics_csv,
)
from nnsmc_pin.simulation.result import SimulationResult

DT = 1e-3


def _result(error, tau, payload_step=None, controller="test"):
    samples = error.shape[0]
    t = np.arange(samples) * DT
    mass = np.zeros(samples) if payload_step is None else np.where(t < payload_step, 0.0, 2.0)
    zeros = np.zeros_like(error)
    return SimulationResult(
        t=t,
        q=error.copy(),
        v=zeros,
        q_ref=zeros,
        v_ref=zeros,
        tau=tau,
        payload_mass=mass,
        controller=controller,
        scenario="hand-made",
        dt=DT,
        log_period=DT,
    )


def test_rmse_and_max_of_a_sampled_sine():
    # Over whole periods, the mean of sin^2 on N > 2 uniform samples is exactly 1/2.
    t = np.arange(1000) * DT
    e = np.column_stack([0.3 * np.sin(2 * np.pi * 5 * t), np.full(1000, -0.2)])
    np.testing.assert_allclose(rmse(e), [0.3 / np.sqrt(2), 0.2], rtol=1e-12, err_msg="RMSE")
    np.testing.assert_allclose(max_abs_error(e), [0.3, 0.2], rtol=1e-12, err_msg="max |e|")


def test_itae_and_effort_of_constants():
    samples = 500
    t = np.arange(samples) * DT
    e = np.column_stack([np.full(samples, 2.0), np.full(samples, -1.0)])
    # sum_k (k dt) |c| dt = |c| dt^2 T (T - 1) / 2
    expected = np.array([2.0, 1.0]) * DT**2 * samples * (samples - 1) / 2
    np.testing.assert_allclose(itae(t, e), expected, rtol=1e-12, err_msg="ITAE of a constant")
    # Time counts from the window start: shifting t changes nothing.
    np.testing.assert_allclose(itae(t + 7.0, e), expected, rtol=1e-9, err_msg="shifted ITAE")
    np.testing.assert_allclose(
        effort(t, 3.0 * e),
        9.0 * np.array([4.0, 1.0]) * samples * DT,
        rtol=1e-12,
        err_msg="effort of a constant torque",
    )


def test_total_variation():
    ramp = np.linspace(0.0, 5.0, 101)
    square = np.append(np.tile([1.0, -1.0], 50), 1.0)  # 100 jumps of 2
    np.testing.assert_allclose(
        total_variation(np.column_stack([ramp, square])),
        [5.0, 200.0],
        rtol=1e-12,
        err_msg="TV of a ramp and an alternating signal",
    )


def test_chattering_index_separates_trend_from_chatter():
    samples = 2000
    t = np.arange(samples) * DT
    trend = 10.0 * np.sin(2 * np.pi * 0.5 * t)
    amplitude = 0.05
    chatter = amplitude * np.where(np.arange(samples) % 2 == 0, 1.0, -1.0)
    values = chattering_index(t, np.column_stack([trend, trend + chatter]), window=0.02)
    # Trend: |tau''| window^2 / 24 = 10 (pi)^2 0.02^2 / 24 = 1.6e-3 at most.
    assert values[0] < 10.0 * np.pi**2 * 0.02**2 / 24
    # Alternating +-A, span 2m + 1 = 21 samples: average +-A / 21, residue A (1 - 1/21).
    np.testing.assert_allclose(
        values[1],
        amplitude * (1 - 1 / 21),
        rtol=0.05,
        err_msg="chattering index of a +-A square wave on a trend",
    )
    assert np.isnan(chattering_index(t[:10], trend[:10], window=0.02)).all()


def test_windows_split_at_the_payload_step():
    samples = 4000  # 4 s, payload step at 2 s
    t = np.arange(samples) * DT
    error = np.where(t[:, None] < 2.0, 1.0, 3.0) * np.ones((1, 3))
    result = _result(error, np.ones((samples, 3)), payload_step=2.0)
    windows = metric_windows(result)
    assert windows == {"whole": (0.0, np.inf), "before": (0.0, 2.0), "after": (2.0, np.inf)}
    np.testing.assert_allclose(
        tracking_metrics(result, *windows["before"]).rmse,
        1.0,
        err_msg="before window holds only the t < 2 s samples",
    )
    np.testing.assert_allclose(
        tracking_metrics(result, *windows["after"]).rmse, 3.0, err_msg="after window starts at the step"
    )
    np.testing.assert_allclose(tracking_metrics(result).rmse, np.sqrt((1 + 9) / 2), err_msg="whole run")
    with pytest.raises(ConfigurationError, match="holds no sample"):
        tracking_metrics(result, 10.0, 11.0)
    assert list(metric_windows(_result(error, error))) == ["whole"]


def test_metrics_csv_has_exactly_the_columns(tmp_path):
    samples = 3000
    error = np.full((samples, 3), 0.01)
    results = [_result(error, np.ones((samples, 3)), 1.5, name) for name in ("pd", "smc")]
    rows = metrics_rows(results)
    assert len(rows) == 2 * 3 * 3  # controllers x windows x joints
    path = write_metrics_csv(rows, tmp_path / "metrics.csv")
    with path.open() as stream:
        table = list(csv.DictReader(stream))
    assert METRICS_COLUMNS == (
        "controller",
        "joint",
        "window",
        "rmse",
        "max_abs",
        "itae",
        "effort",
        "tv",
        "chattering",
        "saturation",
        "over_capacity",
    )
    assert tuple(table[0]) == (
        "controller",
        "joint",
        "window",
        "rmse [rad]",
        "max_abs [rad]",
        "itae [rad s^2]",
        "effort [N^2 m^2 s]",
        "tv [N m]",
        "chattering [N m]",
        "saturation [fraction of samples]",
        "over_capacity [fraction of samples]",
    )
    assert {row["window"] for row in table} == {"whole", "before", "after"}
    assert {row["joint"] for row in table} == {"1", "2", "3"}
    np.testing.assert_allclose(
        [float(row["rmse [rad]"]) for row in table], 0.01, rtol=1e-12, err_msg="rmse column"
    )


def test_over_capacity_counts_the_commands_outside_the_capacity():
    command = np.array([[0.0, 0.0], [10.0, -20.0], [10.5, -20.5], [-11.0, 50.0]])
    lowest = np.array([[-10.0, -20.0]] * 4)
    highest = np.array([[10.0, 40.0]] * 4)
    np.testing.assert_array_equal(
        over_capacity(command, lowest, highest),
        [0.5, 0.5],
        err_msg="share of each joint's commands outside the capacity",
    )
    unknown = lowest.copy()
    unknown[2, 1] = np.nan
    np.testing.assert_array_equal(
        over_capacity(command, unknown, highest),
        [0.5, np.nan],
        err_msg="an unknown bound makes the joint's share NaN",
    )


def test_over_capacity_of_torque_sources_is_the_share_beyond_the_torque_limit():
    samples = 100
    tau_cmd = np.zeros((samples, 3))
    tau_cmd[:10, 1] = 50.0  # beyond joint 2's 43.5 N m in 10 % of the samples
    tau_cmd[:30, 2] = 1e6  # no limit on joint 3
    result = _result(np.zeros((samples, 3)), np.clip(tau_cmd, -43.5, 43.5))
    result.tau_cmd = tau_cmd
    result.torque_limit = np.array([np.inf, 43.5, np.inf])
    np.testing.assert_array_equal(
        tracking_metrics(result).over_capacity,
        [0.0, 0.1, 0.0],
        err_msg="share beyond each joint's torque limit",
    )
    result.torque_limit = None
    np.testing.assert_array_equal(
        tracking_metrics(result).over_capacity,
        [0.0, 0.0, 0.0],
        err_msg="no torque limit, no share beyond it",
    )
