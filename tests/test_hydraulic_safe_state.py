"""The hydraulic safe command (issue 25 §3): spools centred, only leakage flows, the oil holds the arm.

``HydraulicPlant.hold_safe`` in Python and ``HydraulicPlant::hold_safe`` in the kernel are held equal
through the plant server, in every inner-loop mode; held safe for 2 s the arm moves no more than its
chambers' leakage and the oil's compression allow (a bound from the logged flows, not a tuned number),
which the same arm under a zero-torque command breaks, and the bench's oil and energy balances close.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_plant_server import control, ends, served

from nnsmc_pin.plant.hydraulics.balances import energy_balance, oil_balance
from nnsmc_pin.plant.hydraulics.parts import kinematics
from nnsmc_pin.realtime import ServeEnd, plant_run
from nnsmc_pin.scenario.scenario import load_scenario


def bench(mode="torque", sampled_loop=False):
    """paper-bench with its inner loop in ``mode`` (the digital torque loop at 5 kHz with a PI)."""
    scenario = load_scenario("paper-bench")
    loop = dataclasses.replace(scenario.hydraulics.inner_loop, mode=mode)
    if sampled_loop:
        loop = dataclasses.replace(loop, rate=5000.0, integral_time=0.01, pressure_noise=1e4)
    return dataclasses.replace(
        scenario, hydraulics=dataclasses.replace(scenario.hydraulics, inner_loop=loop)
    )


def hold_torque(scenario):
    """The torque the bench starts holding, G(q0): the chambers' pressures at the start."""
    spec = plant_run(scenario, 0.01)
    spec.plant.start(spec.q0, spec.v0)
    return spec.plant.tau_ref.copy()


def serve_bench(scenario, duration, safe_from, command=None):
    """The bench served in lockstep: ``command`` (G(q0) by default) until ``safe_from``, then SAFE."""
    tau = hold_torque(scenario) if command is None else command
    controller, plant = ends("inprocess")
    join = served(plant, plant_run(scenario, duration))
    control(controller, command=lambda frame: tau, safe_from=safe_from)
    result = join()
    assert result.end is ServeEnd.FINISHED
    return result


def python_twin(scenario, duration, safe_from):
    """The same periods on the Python plant, in the simulator's sampled order; (q, v, tau, spool)."""
    spec = plant_run(scenario, duration)
    plant, dt, steps = spec.plant, spec.timing.dt, spec.timing.steps
    first, masses = plant.payload.changes(dt, steps)
    change = 0

    def load(k):
        nonlocal change
        while change < len(first) and k >= first[change]:
            plant.load_payload(float(masses[change]))
            change += 1

    load(0)
    plant.start(spec.q0, spec.v0)
    command = plant.tau_ref.copy()
    substeps = plant.substeps_for(dt, spec.timing.substeps)
    q, v = spec.q0.copy(), spec.v0.copy()
    rows = {name: [] for name in ("q", "v", "tau", "spool")}
    for k in range(steps):
        tau = plant.hold(command, dt) if k < safe_from else plant.hold_safe()
        for name, value in (("q", q), ("v", v), ("tau", tau), ("spool", plant.signals()["spool"])):
            rows[name].append(np.array(value))
        load(k)
        q, v = plant.advance(k * dt, q, v, dt, substeps)
    return {name: np.array(values) for name, values in rows.items()}


@pytest.mark.parametrize(
    "mode, sampled_loop", [("torque", False), ("direct", False), ("valve", False), ("torque", True)]
)
def test_the_safe_command_is_the_same_in_both_engines(mode, sampled_loop):
    scenario = bench(mode, sampled_loop)
    served_run = serve_bench(scenario, 0.3, safe_from=100)
    assert served_run.safe_periods == 200
    twin = python_twin(scenario, 0.3, safe_from=100)
    log = served_run.result
    for name in ("q", "v", "tau", "spool"):
        kernel = log.signals["spool"] if name == "spool" else getattr(log, name)
        scale = max(1.0, float(np.max(np.abs(twin[name]))))
        np.testing.assert_allclose(
            kernel,
            twin[name],
            rtol=0.0,
            atol=1e-9 * scale,
            err_msg=f"{mode}: {name}, kernel against Python",
        )
    spool = log.signals["spool"]
    assert np.max(np.abs(spool[99])) > 1e-4  # the valves were working before
    assert np.max(np.abs(spool[-1])) < 1e-6 * np.max(np.abs(spool[99]))  # and are centred


def drift_bound(plant, log, first, last):
    """The most each actuator can move over rows ``first..last`` with its valve closed [rad or m].

    Chamber a holds ``V_a = c_a sigma(p_a)`` (:mod:`.chamber`) and ``V_a = V_0 + A_a (y - y_lo)``,
    so ``A_a |dy| = |d(c_a sigma)| <= sigma_max |dc_a| + c_max |d sigma|``: the oil that left (the
    leakage, and what the closed valve, reliefs and check valves passed, all in the ledger) and the
    oil's compression by the change of pressure.
    """
    s = log.signals
    passed = sum(
        np.abs(s[f"oil_{name}"][last] - s[f"oil_{name}"][first])
        for name in ("leakage", "valve_a", "relief_a", "check_a")
    )
    sigma = plant.oil.specific_volume(s["p_a"][first : last + 1])
    change = np.abs(sigma[-1] - sigma[0])
    content = np.max(s["content_a"][first : last + 1], axis=0)
    return (np.max(sigma, axis=0) * passed + content * change) / plant.arrays.area_a


def actuator_positions(plant, q):
    return np.array([kinematics(plant, row)[0] for row in q])


def test_held_safe_the_oil_holds_the_arm_and_the_balances_close():
    scenario = bench()
    spec = plant_run(scenario, 2.0)
    plant, dt = spec.plant, spec.timing.dt
    safe = serve_bench(scenario, 2.0, safe_from=0)
    log = safe.result
    first, last = int(0.2 / dt), log.t.size - 1  # after the spools settled
    y = actuator_positions(plant, log.q)
    drift = np.abs(y[last] - y[first])
    bound = drift_bound(plant, log, first, last)
    assert np.all(drift <= bound), (drift, bound)
    s = log.signals
    leaked = np.abs(s["oil_leakage"][last] - s["oil_leakage"][first])
    valve = np.abs(s["oil_valve_a"][last] - s["oil_valve_a"][first])
    assert np.all(valve <= 1e-3 * leaked), (valve, leaked)  # only leakage flows
    # the leakage's own rate: C_l |p_a - p_b| at most, over the interval
    dp = np.max(np.abs(s["p_a"][first:] - s["p_b"][first:]), axis=0)
    assert np.all(leaked <= plant.arrays.leakage * dp * (last - first) * dt * (1 + 1e-9))
    # not vacuous: under a zero-torque command the torque loop empties the chambers' difference and
    # the same arm leaves the bound on every joint (measured: 27x, 6x and 650x it)
    falling = actuator_positions(
        plant, serve_bench(scenario, 2.0, safe_from=10**9, command=np.zeros(3)).result.q
    )
    moved = np.abs(falling[last] - falling[first])
    assert np.all(moved > bound), (moved, bound)
    oil = oil_balance(s)
    assert oil.relative_error.max() < 1e-6, oil.relative_error
    start, end = (plant.stored_energy(plant.logged_state(log, row)) for row in (0, -1))
    energy = energy_balance(s, start, end)
    assert energy.relative_error < 1e-4, energy
