"""The valve mode and the valve and seal imperfections of issue 17 §2: checks that could fail."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from test_hydraulics import Q_MID, _bench_file

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plant.hydraulics import HydraulicPlant, load_hydraulic_parameters
from nnsmc_pin.plant.hydraulics.end_stop import end_stop_force
from nnsmc_pin.plant.hydraulics.parameter_file import BUNDLED_PARAMETERS
from nnsmc_pin.plant.hydraulics.seal_friction import SealFrictionArrays, seal_friction_force
from nnsmc_pin.plant.hydraulics.servo_valve import ServoValve
from nnsmc_pin.plant.runge_kutta import rk4_state_step
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.experiment import controller_run


@pytest.fixture(scope="module")
def parameters():
    """The bundled bench; ``robot`` is conftest's, the bundled 3-DOF arm."""
    return load_hydraulic_parameters()


def _with(parameters, mode=None, flow_feedforward=None, **valve):
    loop = parameters.inner_loop
    if mode is not None:
        loop = dataclasses.replace(loop, mode=mode)
    if flow_feedforward is not None:
        loop = dataclasses.replace(loop, flow_feedforward=flow_feedforward)
    return dataclasses.replace(
        parameters, inner_loop=loop, valve=dataclasses.replace(parameters.valve, **valve)
    )


def _state(plant, rng, spread=1.0):
    """A random state around Q_MID: velocities, pressures in (0.1, 0.9) p_s, spools in (-1, 1)."""
    n, ps = plant.nv, plant.parameters.fluid.supply_pressure
    x = np.concatenate(
        (
            Q_MID + 0.1 * rng.standard_normal(n),
            spread * rng.standard_normal(n),
            np.ones(2 * n),
            rng.uniform(-1.0, 1.0, n),
            rng.standard_normal(n),
            [ps],
        )
    )
    pressures = ps * rng.uniform(0.1, 0.9, 2 * n)
    return plant.with_pressures(x, pressures[:n], pressures[n:])


# -- valve mode ------------------------------------------------------------------------------------


def test_valve_mode_commands_full_opening_at_the_stall_force(parameters, robot, rng):
    """``u = F* / F_stall``: +-1 at the stall torques of :mod:`.capacity`, linear in between."""
    plant = HydraulicPlant(robot, _with(parameters, "valve"))
    capacity = plant.torque_capacity()
    x = _state(plant, rng)
    q = x[:3]
    low, high = (np.asarray(end)[0] for end in capacity.bounds(q))
    sign = np.sign(plant.kinematics(q)[1])  # joint 3's Jacobian is negative: high torque retracts
    for torque, expected in ((high, 1.0), (low, -1.0), (0.25 * high, 0.25), (0.5 * low, -0.5)):
        command = plant.terms(x, torque).command
        np.testing.assert_allclose(command, sign * expected, rtol=1e-12, err_msg=f"tau* = {torque}")


def test_valve_mode_never_reads_the_pressures(parameters, robot, rng):
    """Other pressures in the state leave the valve mode's command as it was, bit for bit.

    The torque loop's command moves with them (so the check can see a pressure read).
    """
    tau = np.array([3.0, 40.0, 10.0])
    for feedforward in (False, True):
        plant = HydraulicPlant(robot, _with(parameters, "valve", flow_feedforward=feedforward))
        torque_loop = HydraulicPlant(robot, _with(parameters, "torque"))
        x = _state(plant, rng)
        other = x.copy()
        other[6:12] = rng.uniform(0.0, plant.parameters.fluid.supply_pressure, 6)
        np.testing.assert_array_equal(
            plant.terms(other, tau).command,
            plant.terms(x, tau).command,
            err_msg="valve-mode command with other pressures",
        )
        moved = torque_loop.terms(other, tau).command - torque_loop.terms(x, tau).command
        assert np.all(np.abs(moved) > 1e-6), moved


def test_valve_mode_feedforward_passes_the_motion_flow_at_mid_pressure(parameters, robot, rng):
    """With a zero torque command the feed-forward opening passes ``A_a y'`` at mid pressure."""
    plant = HydraulicPlant(robot, _with(parameters, "valve", flow_feedforward=True))
    off = HydraulicPlant(robot, _with(parameters, "valve"))
    x = _state(plant, rng, spread=0.5)
    terms = plant.terms(x, np.zeros(3))
    fluid = plant.parameters.fluid
    mid = np.full(3, 0.5 * (fluid.supply_pressure + fluid.tank_pressure))
    flow_a, _ = plant.valve.flows(terms.command, mid, mid, fluid.supply_pressure, 0.0)
    np.testing.assert_allclose(
        flow_a,
        plant.arrays.area_a * terms.ydot,
        rtol=1e-12,
        err_msg="feed-forward flow of chamber A against A_a y'",
    )
    np.testing.assert_array_equal(
        off.terms(x, np.zeros(3)).command,
        0.0,
        err_msg="valve-mode command without feed-forward at zero torque",
    )


def test_the_scenario_key_selects_the_valve_mode_and_it_runs(tmp_path):
    scenario = load_scenario(_bench_file(tmp_path, "valve.toml", 'inner_loop = "valve"'))
    assert scenario.hydraulics.inner_loop.mode == "valve"
    result = execute(controller_run(scenario, "smc", duration=0.2), "native")
    assert np.isfinite(result.q).all()
    assert np.abs(result.signals["valve_command"]).max() > 0.0


# -- valve imperfections ---------------------------------------------------------------------------


def test_null_leakage_is_the_underlapped_valves_centred_flow(parameters):
    """At the centred spool every edge is open by ``u0 / (1 + u0)`` (Merritt's underlapped valve).

    The turbulent law holds to 0.5 % for drops above ten times the laminar transition (1 bar).
    """
    underlap = 0.02
    valve = ServoValve(dataclasses.replace(parameters.valve, underlap=underlap))
    k, ps = valve.flow_coefficient, parameters.fluid.supply_pressure
    p_a, p_b = np.array([3.0e6, 5.0e6, 7.5e6]), np.array([6.0e6, 5.0e6, 2.0e6])
    q_a, q_b = valve.flows(np.zeros(3), p_a, p_b, ps, 0.0)
    edge = k * underlap / (1.0 + underlap)
    np.testing.assert_allclose(
        q_a,
        edge * (np.sqrt(ps - p_a) - np.sqrt(p_a)),
        rtol=5e-3,
        err_msg="centred underlapped valve: flow of chamber A",
    )
    np.testing.assert_allclose(
        q_b,
        edge * (np.sqrt(ps - p_b) - np.sqrt(p_b)),
        rtol=5e-3,
        err_msg="centred underlapped valve: flow of chamber B",
    )
    assert q_a[1] == q_b[1] == 0.0  # at mid pressure the centred valve only leaks to tank
    # beyond the underlap only the forward edges pass oil, with the gain 1 / (1 + u0)
    x = np.array([0.5, 1.0, 0.03])
    q_a, q_b = valve.flows(x, p_a, p_b, ps, 0.0)
    gain = k * (x + underlap) / (1 + underlap)
    np.testing.assert_allclose(
        q_a,
        gain * np.sqrt(ps - p_a),
        rtol=5e-3,
        err_msg="beyond the underlap: flow of chamber A, gain 1 / (1 + u0)",
    )
    np.testing.assert_allclose(
        q_b,
        -gain * np.sqrt(p_b),
        rtol=5e-3,
        err_msg="beyond the underlap: flow of chamber B, gain 1 / (1 + u0)",
    )
    critical = ServoValve(parameters.valve)
    np.testing.assert_array_equal(
        critical.flows(np.zeros(3), p_a, p_b, ps, 0.0)[0],
        0.0,
        err_msg="critically centred valve at zero opening",
    )
    np.testing.assert_allclose(  # the rated flow at full opening is kept
        valve.flows(np.ones(3), p_a, p_b, ps, 0.0)[0],
        critical.flows(np.ones(3), p_a, p_b, ps, 0.0)[0],
        rtol=1e-15,
        err_msg="rated flow at full opening, underlapped against critical",
    )


def _spool_run(valve, command, h=1e-5, period=1e-3):
    """RK4 of the spool alone under ``command(t)``, the play's memory sampled every ``period``."""
    steps = round(period / h)
    x, memory, log = np.zeros(2), np.zeros(1), []
    for k in range(len(command)):
        u = np.array([command[k]])
        memory = valve.played(u, memory)  # the plant's hold
        target = valve.played(u, memory)

        def f(_, z, target=target):
            return np.array([z[1], valve.spool_acceleration(target, z[:1], z[1:])[0]])

        for _ in range(steps):
            x = rk4_state_step(f, 0.0, x, h)
        log.append((x[0], x[1], memory[0]))
    return np.array(log)


def test_slew_limit_bounds_the_spool_velocity(parameters):
    """Full-opening steps: ``|x_v'| <= r``, reached; without the limit the spool is faster."""
    command = np.concatenate((np.full(30, 1.0), np.full(30, -1.0)))
    free = _spool_run(ServoValve(parameters.valve), command)
    assert np.abs(free[:, 1]).max() > 200.0
    limit = 50.0
    limited = _spool_run(ServoValve(dataclasses.replace(parameters.valve, slew_limit=limit)), command)
    speed = np.abs(limited[:, 1])
    assert speed.max() <= limit * (1.0 + 1e-9), speed.max()
    assert speed.max() > 0.99 * limit
    # the stroke from centre to full opening takes at least 1 / r
    assert limited[int(1.0 / limit / 1e-3) - 2, 0] < 1.0 - 1e-3


def test_hysteresis_width_shows_in_a_slow_triangle(parameters, robot):
    """A 1 Hz triangle of +-0.5: the spool's up and down sweeps differ by the play's width.

    Through the plant: its ``hold`` samples the play's memory, its valve mode maps the torque
    to the command. The spool lags its target by ``2 zeta / omega_v`` (2.8 ms, a second-order
    system's lag behind a ramp) less half the 1 ms hold (the log takes the spool at the end of
    the period whose command was sampled at its start) times the sweep rate 2 1/s on each sweep,
    which adds 2 x 4.6e-3 to the width.
    """
    width = 0.04
    plant = HydraulicPlant(robot, _with(parameters, "valve", hysteresis=width))
    stall = plant.arrays.area_a[0] * plant.parameters.fluid.supply_pressure
    t = np.arange(0.0, 2.25, 1e-3)
    command = 0.5 * (2.0 / math.pi) * np.arcsin(np.sin(2.0 * math.pi * t))
    outputs = []
    for u in command:
        plant.hold(np.array([u * stall, 0.0, 0.0]), 1e-3)
        outputs.append(plant.spool_memory[0])
    outputs = np.array(outputs)
    rising = (np.gradient(command) > 0) & (t > 1.25)  # one falling, then one rising sweep
    falling = (np.gradient(command) < 0) & (t > 1.25)
    at = np.abs(command) < 0.2
    np.testing.assert_allclose(
        command[rising & at] - outputs[rising & at],
        width / 2,
        atol=1e-12,
        err_msg="rising sweep: the spool lags the command by half the width",
    )
    np.testing.assert_allclose(
        outputs[falling & at] - command[falling & at],
        width / 2,
        atol=1e-12,
        err_msg="falling sweep: the spool leads the command by half the width",
    )
    spool = _spool_run(plant.valve, command, h=1e-4)[:, 0]
    lag = (2.0 * parameters.valve.damping / parameters.valve.omega - 0.5e-3) * 2.0
    up = np.interp(0.0, command[rising], spool[rising])
    down = np.interp(0.0, command[falling][::-1], spool[falling][::-1])
    np.testing.assert_allclose(
        down - up,
        width + 2.0 * lag,
        rtol=0.01,
        err_msg="hysteresis loop width at zero command: width + 2 lags",
    )


# -- seal friction ---------------------------------------------------------------------------------


def _seals(rng, n=50):
    coulomb = rng.uniform(0.0, 100.0, n)
    return SealFrictionArrays(
        coulomb=coulomb,
        breakaway=coulomb + rng.uniform(0.0, 50.0, n),
        pressure_coefficient=rng.uniform(0.0, 5e-6, n),
        viscous=rng.uniform(0.0, 500.0, n),
        stribeck_velocity=rng.uniform(1e-3, 5e-2, n),
        smoothing_velocity=rng.uniform(1e-4, 1e-2, n),
    )


def test_seal_friction_is_its_formula_and_only_dissipates(rng):
    seals = _seals(rng)
    ydot = rng.standard_normal(50) * 0.05
    p_a, p_b = rng.uniform(-1e5, 1e7, 50), rng.uniform(-1e5, 1e7, 50)
    force = seal_friction_force(seals, ydot, p_a, p_b)
    for i in range(50):
        expected = (
            math.tanh(ydot[i] / seals.smoothing_velocity[i])
            * (
                seals.coulomb[i]
                + seals.pressure_coefficient[i] * max(p_a[i] + p_b[i], 0.0)
                + (seals.breakaway[i] - seals.coulomb[i])
                * math.exp(-((ydot[i] / seals.stribeck_velocity[i]) ** 2))
            )
            + seals.viscous[i] * ydot[i]
        )
        np.testing.assert_allclose(force[i], expected, rtol=1e-13, err_msg=f"sample {i}")
    assert np.all(force * ydot >= 0.0), (force * ydot).min()
    np.testing.assert_array_equal(
        seal_friction_force(seals, np.zeros(50), p_a, p_b), 0.0, err_msg="seal friction at rest"
    )
    # the Stribeck dip: at v_s the force is below breakaway, far beyond it near Coulomb + viscous
    slow = seal_friction_force(seals, 10 * seals.smoothing_velocity, np.zeros(50), np.zeros(50))
    assert np.all(slow <= seals.breakaway + seals.viscous * 10 * seals.smoothing_velocity + 1e-9)


def test_seal_friction_enters_the_actuator_torque_as_eq_5(parameters, robot, rng):
    """``tau = J (F_h - F_seal + F_stop)``: the torques with and without seals differ by ``J F_seal``."""
    actuators = tuple(
        dataclasses.replace(
            a, seal_coulomb=20.0, seal_breakaway=30.0, seal_viscous=5.0, seal_pressure_coefficient=1e-6
        )
        for a in parameters.actuators
    )
    with_seals = HydraulicPlant(robot, dataclasses.replace(parameters, actuators=actuators))
    without = HydraulicPlant(robot, parameters)
    x = _state(without, rng)
    terms, bare = with_seals.terms(x, np.zeros(3)), without.terms(x, np.zeros(3))
    seal = seal_friction_force(with_seals.seal_friction, terms.ydot, terms.p_a, terms.p_b)
    assert np.all(np.abs(seal) > 1.0)
    np.testing.assert_allclose(
        bare.torque - terms.torque,
        terms.jacobian * seal,
        rtol=1e-9,
        err_msg="torque difference without and with seals against J F_seal",
    )
    # the power the seals take from the arm, -tau_seal . v, is never negative
    assert np.all(terms.jacobian * seal * x[3:6] >= 0.0)


# -- everything off, bad values --------------------------------------------------------------------


def test_every_element_off_is_the_model_without_it(parameters, robot, rng):
    """Zeros switch each element off exactly: the same numbers as the model without it.

    The flows of the critically centred valve, the unlimited spool's equation, no play, and no
    seal force: bit for bit (the runs of ``paper-bench`` were also bit-identical to those before
    these elements existed, in both engines).
    """
    valve = ServoValve(parameters.valve)
    u, x, xdot = rng.uniform(-2, 2, 3), rng.uniform(-1, 1, 3), rng.standard_normal(3)
    w, zeta = parameters.valve.omega, parameters.valve.damping
    np.testing.assert_array_equal(
        valve.spool_acceleration(u, x, xdot),
        w * w * (np.clip(u, -1, 1) - x) - 2 * zeta * w * xdot,
        err_msg="spool acceleration without limits or play",
    )
    assert valve.played(u, np.zeros(3)) is u
    plant = HydraulicPlant(robot, parameters)
    state = _state(plant, rng)
    state[2] = 0.03  # joint 3's piston past its stop: the stop force is on
    terms = plant.terms(state, np.zeros(3))
    p_a, p_b = terms.p_a, terms.p_b
    a = plant.arrays
    stop = end_stop_force(terms.y, terms.ydot, a.stop_low, a.stop_high, a.stop_stiffness, a.stop_damping)
    assert stop[2] != 0.0
    np.testing.assert_array_equal(
        terms.torque,
        terms.jacobian * (a.area_a * p_a - a.area_b * p_b + stop),
        err_msg="torque without seals or play: J (A_a p_a - A_b p_b + F_stop)",
    )


@pytest.mark.parametrize(
    "table, line, message",
    [
        ("valve", "slew_limit = -1.0", r"slew_limit.*-1\.0"),
        ("valve", "hysteresis = 1.0", r"\[valve\] valve hysteresis must be in \[0, 1\), got 1\.0"),
        ("valve", "underlap = 1.5", r"\[valve\] valve underlap must be in \[0, 1\), got 1\.5"),
        ("valve", "underlap = 0.01\noverlap = 0.02", r"either overlap \(0\.02\) or underlap \(0\.01\)"),
        ("actuators.joint3", "seal_coulomb = 10.0\nseal_breakaway = 5.0", r"joint3.*breakaway = 5\.0"),
        ("actuators.joint3", "seal_viscous = -1.0", r"seal_viscous.*-1\.0"),
        ("actuators.joint1", "seal_smoothing_velocity = 0.0", r"seal_smoothing_velocity.*0\.0"),
        ("inner_loop", "flow_feedforward = 1", r"flow_feedforward.*true or false"),
    ],
)
def test_bad_valve_and_seal_values_are_refused_with_the_value(tmp_path, table, line, message):
    text = BUNDLED_PARAMETERS.read_text()
    for entry in line.splitlines():
        text = _set(text, table, entry)
    path = tmp_path / "bench.toml"
    path.write_text(text)
    with pytest.raises(ConfigurationError, match=message):
        load_hydraulic_parameters(path)


def _set(text, table, entry):
    """``text`` with ``entry`` (``key = value``) set in ``[table]``: replaced, or added first."""
    start = text.index(f"[{table}]\n")
    end = text.find("\n[", start + 1)
    end = len(text) if end < 0 else end
    key = entry.split("=")[0].strip()
    body, count = re.subn(rf"^{key} = .*$", entry, text[start:end], count=1, flags=re.MULTILINE)
    if not count:
        body = body.replace(f"[{table}]\n", f"[{table}]\n{entry}\n", 1)
    return text[:start] + body + text[end:]
