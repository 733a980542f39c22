"""Dormand-Prince 5(4) and fixed-step RK4: order, error control, guards, configuration."""

import math

import numpy as np
import pytest

from nnsmc_pin import ConfigurationError, SimulationDivergedError, load_robot
from nnsmc_pin.plant.dormand_prince import DormandPrince45
from nnsmc_pin.plant.integrator_table import integrator_from_table
from nnsmc_pin.plant.integrators import FixedStepRK4
from nnsmc_pin.plant.plant import Plant
from nnsmc_pin.plant.runge_kutta import (
    DP5_STABILITY_LIMIT,
    dp45_dense_output,
    dp45_interpolate,
    dp45_stages,
    dp45_step,
    integrate,
    joint_rate,
    rk4_state_step,
)

OMEGA = np.array([1.0, 2.0])
"""Two uncoupled harmonic oscillators, q'' = -omega^2 q [rad/s]: smooth, with an exact solution."""


def _oscillator(t, q, v):
    return -(OMEGA**2) * q


def _exact(t):
    return np.cos(OMEGA * t), -OMEGA * np.sin(OMEGA * t)


def _fixed_dp45(accel, q, v, h, steps):
    a = None
    for k in range(steps):
        q, v, a, _ = dp45_step(accel, k * h, q, v, h, a)
    return q, v


def test_dp45_is_fifth_order():
    """Global error over 3 s with fixed steps: halving h divides it by 2^5 = 32.

    With h omega_max = 0.1 and 0.05 the next-order term moves the observed order by about
    h omega = 0.05 (measured 4.95 and 4.98), so 5 +- 0.25 separates DP5 from the fourth-order
    solution (4) and from an accidental sixth order (6).
    """
    horizon = 3.0
    q0, v0 = _exact(0.0)
    q_end, v_end = _exact(horizon)
    errors = []
    for steps in (60, 120, 240):
        q, v = _fixed_dp45(_oscillator, q0, v0, horizon / steps, steps)
        errors.append(np.abs(np.r_[q - q_end, v - v_end]).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(orders, 5.0, atol=0.25, err_msg=f"observed orders, errors {errors}")


def test_first_order_rk4_is_fourth_order_and_the_arms_rk4_bit_for_bit():
    """``rk4_state_step`` on the oscillators as ``x = (q, v)``: halving h divides the error over
    3 s by 2^4 = 16 (h omega <= 0.1, so the next term moves the order by < 0.1); each step equals
    :func:`rk4_step`'s bit for bit: the arm steps through the one RK4."""

    def rate(t, x):
        return np.r_[x[2:], _oscillator(t, x[:2], x[2:])]

    horizon, x0 = 3.0, np.r_[_exact(0.0)]
    errors = []
    for steps in (60, 120, 240):
        x, h = x0, horizon / steps
        for k in range(steps):
            q, v = integrate(_oscillator, x[:2], x[2:], h, 1, k * h)
            x = rk4_state_step(rate, k * h, x, h)
            np.testing.assert_array_equal(x, np.r_[q, v], err_msg="vs rk4_step")
        errors.append(np.abs(x - np.r_[_exact(horizon)]).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(orders, 4.0, atol=0.1, err_msg=f"observed orders, errors {errors}")


def test_dp45_error_estimate_is_the_local_error_of_order_four():
    """The embedded estimate is the local error of the 4th-order solution, O(h^5) per step."""
    q, v = np.array([1.1, 0.1]), np.array([0.3, -2.0])
    estimates = [np.abs(dp45_step(_oscillator, 0.0, q, v, h)[3]).max() for h in (0.1, 0.05, 0.025)]
    ratios = np.array(estimates[:-1]) / np.array(estimates[1:])
    np.testing.assert_allclose(ratios, 32.0, rtol=0.05, err_msg=f"estimates {estimates}")


def test_dp45_fsal_acceleration_is_the_end_state_acceleration():
    q, v, a, _ = dp45_step(_oscillator, 0.0, np.array([1.0, 0.5]), np.array([0.0, 1.0]), 0.1)
    np.testing.assert_allclose(
        a,
        _oscillator(0.1, q, v),
        rtol=0,
        atol=1e-15,
        err_msg="stage 7 is accel(t + h, y_next): first same as last",
    )


def test_dp45_global_error_is_proportional_to_the_tolerance():
    """Error-per-step control with local extrapolation: h ~ tol^(1/5), global error ~ h^5 ~ tol.

    Over four decades of tolerance the error stays within [1, 10] tol (measured 2.6 to 4.1) and
    its log-log slope is 1 +- 0.15 (measured 1.06); a controller that ignored the tolerance, or
    one tuned for a fourth-order propagation (slope 4/5), fails.
    """
    horizon = 3.0
    q0, v0 = _exact(0.0)
    q_end, v_end = _exact(horizon)
    tolerances = np.array([1e-6, 1e-7, 1e-8, 1e-9])
    errors = []
    for tol in tolerances:
        integrator = DormandPrince45(rtol=tol, atol=tol)
        q, v = integrator.advance(_oscillator, 0.0, horizon, q0, v0, _oscillator(0.0, q0, v0))
        errors.append(np.abs(np.r_[q - q_end, v - v_end]).max())
    errors = np.array(errors)
    np.testing.assert_array_less(errors, 10.0 * tolerances, err_msg="error above 10 tol")
    np.testing.assert_array_less(tolerances, errors, err_msg="error suspiciously below tol")
    slope = np.polyfit(np.log10(tolerances), np.log10(errors), 1)[0]
    np.testing.assert_allclose(slope, 1.0, atol=0.15, err_msg=f"log-log slope, errors {errors}")


@pytest.fixture(scope="module")
def free_plant():
    plant = Plant(load_robot())
    zero = np.zeros(plant.nv)
    return plant, (lambda t, q, v: plant.accel(q, v, zero))


def test_dp45_conserves_the_energy_of_the_free_plant(free_plant):
    """Torque- and friction-free swing over 1 s with the default tolerances.

    The error control bounds the state error at about the tolerance, so the energy drift follows
    it: measured 3e-8 (relative) at the defaults, 8e-7 at a tenfold looser and 3e-9 at a tenfold
    tighter tolerance. The bound 3e-7 therefore fails if the tolerance is not honoured by a
    factor of 10.
    """
    plant, accel = free_plant
    q0, v0 = np.array([0.0, 2.5, 0.6]), np.array([0.3, 0.0, 0.0])
    energy0 = sum(plant.energy(q0, v0))
    drifts = []
    for integrator in (DormandPrince45(), DormandPrince45(rtol=1e-8, atol=(1e-10, 1e-7))):
        q, v = integrator.advance(accel, 0.0, 1.0, q0, v0, accel(0.0, q0, v0))
        assert np.abs(v).max() > 1.0, "the arm must actually move"
        drifts.append(abs(sum(plant.energy(q, v)) - energy0) / abs(energy0))
    np.testing.assert_array_less(drifts[0], 3e-7, err_msg="relative energy drift, defaults")
    np.testing.assert_array_less(drifts[1], drifts[0], err_msg="a tighter tolerance drifts less")


def test_dp45_steps_near_its_stability_limit_on_a_stiff_pole():
    """On qddot = -c qdot with c = 2e4 1/s, accuracy needs no small step once the transient is
    gone, so the accepted steps settle near the stability limit 3.3 / c = 1.65e-4 s."""
    c = 2.0e4
    integrator = DormandPrince45(rtol=1e-7, atol=1e-9)
    q, v = np.array([0.0]), np.array([1.0])
    lengths = []
    for k in range(20):  # 20 control periods of 1 ms, the step carried over between them
        before = integrator.stats.accepted
        q, v = integrator.advance(lambda t, q, v: -c * v, k * 1e-3, (k + 1) * 1e-3, q, v, -c * v)
        lengths.append(1e-3 / (integrator.stats.accepted - before))
    mean_step = np.mean(lengths[10:])
    assert 0.3 * DP5_STABILITY_LIMIT / c < mean_step < DP5_STABILITY_LIMIT / c, lengths
    np.testing.assert_allclose(q, 1.0 / c, rtol=1e-6, err_msg="q -> v0 / c")


def test_dp45_stops_at_a_finite_time_blow_up():
    """qddot = 2 q^3 with q(0) = qdot(0) = 1 has q = 1 / (1 - t): it leaves every bound at t = 1."""
    integrator = DormandPrince45()
    with (
        np.errstate(over="ignore", invalid="ignore"),
        pytest.raises(SimulationDivergedError, match="min_step") as info,
    ):
        integrator.advance(
            lambda t, q, v: 2.0 * q**3, 0.0, 2.0, np.ones(1), np.ones(1), 2.0 * np.ones(1)
        )
    np.testing.assert_allclose(info.value.time, 1.0, atol=1e-3, err_msg="blow-up time")
    assert info.value.joint == 0


def test_dp45_stops_on_a_non_finite_acceleration():
    with pytest.raises(SimulationDivergedError, match=r"t = 0\.5 s"):
        DormandPrince45().advance(
            lambda t, q, v: np.full(1, np.nan if t > 0.5 else 0.0),
            0.0,
            1.0,
            np.zeros(1),
            np.zeros(1),
            np.zeros(1),
        )


def _duffing(t, q, v):
    """A forced, damped Duffing oscillator [rad/s^2]: smooth and nonlinear in q and in t."""
    return -q - 0.3 * q**3 - 0.1 * v + np.sin(2.0 * t)


def _one_dp45_step(accel, t, y, h):
    n = y.shape[0] // 2
    stages = np.empty((7, 2 * n))
    stages[0] = np.r_[y[n:], accel(t, y[:n], y[n:])]
    y_new = dp45_stages(joint_rate(accel, n), t, y, h, stages)
    return y_new, dp45_dense_output(y, y_new, stages, h)


def _fine_rk4(accel, t, y, duration, steps=400):
    n = y.shape[0] // 2
    q, v = integrate(accel, y[:n], y[n:], duration / steps, steps, t)
    return np.r_[q, v]


@pytest.mark.parametrize("seed", range(4))
def test_dp45_dense_output_is_of_order_four_inside_the_step(seed):
    """The dense output at interior fractions of one step, against a direct integration to there
    (RK4 with 400 steps, accurate to 1e-13 here): its local error is O(h^5), so halving h divides
    it by 32 (measured 31-33; Hermite's cubic from the end slopes alone would give 16), and at
    the ends it is the step's start and its fifth-order end to rounding."""
    rng = np.random.default_rng(seed)
    y0, t0 = rng.uniform(-1.0, 1.0, 4), rng.uniform(0.0, 3.0)
    accel = _duffing
    errors = []
    for h in (0.2, 0.1, 0.05):
        y_new, dense = _one_dp45_step(accel, t0, y0, h)
        np.testing.assert_allclose(
            dp45_interpolate(dense, 0.0),
            y0,
            rtol=0,
            atol=1e-15,
            err_msg=f"dense output at the step's start, h = {h}",
        )
        np.testing.assert_allclose(
            dp45_interpolate(dense, 1.0),
            y_new,
            rtol=0,
            atol=1e-15,
            err_msg=f"dense output at the step's end, h = {h}",
        )
        errors.append(
            max(
                np.abs(dp45_interpolate(dense, theta) - _fine_rk4(accel, t0, y0, theta * h)).max()
                for theta in (0.25, 0.5, 0.8)
            )
        )
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(orders, 5.0, atol=0.4, err_msg=f"local orders, errors {errors}")


@pytest.mark.parametrize("rtol", [1e-6, 1e-8])
def test_dp45_across_instants_reads_the_instants_from_the_dense_output(rtol):
    """With ``restart="at_jumps"`` and nothing jumping, steps run across the 1 ms instants (here
    one step per 20-130 instants) and each instant's state is the dense output's. Against the
    exact solution of the oscillators over 3 s the error at every instant stays at the size the
    tolerance sets for the step ends (measured 2.1 rtol at rtol = 1e-6, 1.9 rtol at 1e-8; the
    amplitudes are 1 and 2), and without restarts no evaluation is spent at the instants."""
    dt, periods = 1e-3, 3000
    integrator = DormandPrince45(rtol=rtol, atol=1e-2 * rtol, restart="at_jumps")
    q, v = _exact(0.0)
    worst = 0.0
    for k in range(periods):
        t = k * dt
        restart = integrator.restarts(k == 0)
        a = _oscillator(t, q, v) if restart else None
        q, v = integrator.advance(_oscillator, t, t + dt, q, v, a, restart=restart, stop_at=periods * dt)
        q_exact, v_exact = _exact((k + 1) * dt)
        worst = max(worst, float(np.abs(np.r_[q - q_exact, v - v_exact]).max()))
    stats = integrator.stats
    assert stats.restarts == 1 and stats.accepted < periods / 20, stats
    assert stats.evaluations == 6 * (stats.accepted + stats.rejected)
    assert worst < 10.0 * rtol, f"dense output error {worst:.3g} at rtol {rtol:g}"


def test_dp45_stops_exactly_at_a_jump_and_restarts_there():
    """A jump announced by ``stop_at`` (here at t = 50 ms of 100) ends a step exactly there and
    none crosses it, so the restart starts from a step's end; the steps run across the other
    instants."""
    dt, jump = 1e-3, 50
    integrator = DormandPrince45(restart="at_jumps")
    q, v = _exact(0.0)
    for k in range(2 * jump):
        restart = integrator.restarts(k in (0, jump))
        stop = jump if k < jump else 2 * jump
        a = _oscillator(k * dt, q, v) if restart else None
        q, v = integrator.advance(
            _oscillator, k * dt, (k + 1) * dt, q, v, a, restart=restart, stop_at=stop * dt
        )
        if k + 1 == jump:
            assert integrator._t == jump * dt, "a step ends exactly at the jump"
            np.testing.assert_allclose(
                np.r_[q, v], integrator._y, rtol=0, atol=0, err_msg="the step's end, not the dense"
            )
    assert integrator.stats.restarts == 2 and integrator.stats.accepted < jump, integrator.stats
    np.testing.assert_allclose(
        np.r_[q, v],
        np.r_[_exact(2 * jump * dt)],
        rtol=0,
        atol=1e-8,
        err_msg="state after the jump against the exact solution",
    )


def test_rk4_advance_matches_integrate():
    integrator = FixedStepRK4(0.01)
    q0, v0 = _exact(0.0)
    q, v = integrator.advance(_oscillator, 0.0, 0.5, q0, v0, _oscillator(0.0, q0, v0))
    q_ref, v_ref = integrate(_oscillator, q0, v0, 0.01, 50)
    np.testing.assert_allclose(
        np.r_[q, v], np.r_[q_ref, v_ref], rtol=0, atol=1e-15, err_msg="same steps, same result"
    )
    assert integrator.stats.accepted == 50 and integrator.stats.evaluations == 4 * 50 - 1


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"rtol": 0.0}, "rtol"),
        ({"atol": -1e-9}, "atol"),
        ({"atol": (1e-9, math.nan)}, "atol"),
        ({"safety": 1.5}, "safety"),
        ({"min_step": 1e-3, "max_step": 1e-4}, "min_step < max_step"),
        ({"max_rejections": 0}, "max_rejections"),
        ({"restart": "never"}, r"restart must be one of \['each_instant', 'at_jumps'\]"),
    ],
)
def test_dp45_rejects_bad_options(kwargs, message):
    with pytest.raises(ConfigurationError, match=message):
        DormandPrince45(**kwargs)


@pytest.mark.parametrize(
    "table, message",
    [
        ({"method": "euler"}, r"method: must be one of \['dp45', 'ros2', 'rk4'\]"),
        ({"method": "rk4"}, "missing required key 'step'"),
        ({"method": "dp45", "step": 1e-4}, "unknown key 'step'; did you mean 'min_step'"),
        ({"method": "dp45", "rtol": True}, "rtol: must be a number"),
        ({"method": "dp45", "restart": "never"}, "restart: must be one of"),
        ({"method": "ros2", "restart": "at_jumps"}, "unknown key 'restart'"),
    ],
)
def test_integrator_table_errors(table, message):
    with pytest.raises(ConfigurationError, match=message):
        integrator_from_table(table)


def test_integrator_table_builds_both_methods():
    dp45 = integrator_from_table({"rtol": 1e-6, "atol": [1e-8, 1e-5]})
    assert isinstance(dp45, DormandPrince45) and dp45.atol == (1e-8, 1e-5)
    assert dp45.restart == "at_jumps"
    for restart in ("each_instant", "at_jumps"):
        chosen = integrator_from_table({"restart": restart})
        assert isinstance(chosen, DormandPrince45) and chosen.restart == restart
        assert chosen.kernel_spec().restart == restart
    rk4 = integrator_from_table({"method": "rk4", "step": 5e-5})
    assert isinstance(rk4, FixedStepRK4) and rk4.step == 5e-5
    rk4.check_period(1e-3)
    with pytest.raises(ConfigurationError, match="whole multiple of the RK4 step"):
        FixedStepRK4(3e-4).check_period(1e-3)
