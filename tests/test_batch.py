"""The batched simulator against the scalar path, run by run.

Tolerances: the batched laws do the scalar arithmetic operation by operation, except ``G^`` by
``rnea(q, 0, 0)``, ``diag(M^-1)`` by ``aba`` and sums over stages and joints in another order,
each a rounding-level (1e-16 relative) difference. On these short runs they grow to about 1e-13 in
torque (a stiff closed loop near the vertical pose amplifies them), far below the 1e-9 of the
requirement, which is the tolerance asserted.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.batched import batch_controllers
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError
from nnsmc_pin.simulation.batch import simulate_batch
from nnsmc_pin.simulation.integrators import FixedStepRK4, integrator_from_table
from nnsmc_pin.simulation.plant import PayloadSchedule
from nnsmc_pin.simulation.simulator import build_plant, simulate

ATOL = 1e-9

# Per-run gains; the index picks the nominal model (1: a nominal model that believes in 0.5 kg).
RUNS = (
    ("pd", {}, 0),
    ("pdg", {"kp": 80.0}, 0),
    ("smc", {}, 0),
    ("smc", {"robust_gain": 10.0}, 1),
    ("nnsmc", {}, 0),
    ("nnsmc", {"k1": [10.0, 12.0, 14.0]}, 1),
)


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def _case(robot, name: str, duration: float):
    scenario = dataclasses.replace(load_scenario(name), duration=duration)
    nominal = (robot, robot.with_payload(0.5))
    # Each run its own payload mass and step time.
    plants = [
        build_plant(
            dataclasses.replace(
                scenario,
                payload=PayloadSchedule(np.array([0.0, 0.05 * (i + 1)]), np.array([0.0, 0.5 + i])),
            ),
            robot,
        )
        for i in range(len(RUNS))
    ]

    def controllers():
        return [make_controller(n, nominal[m], scenario.dt, **g) for n, g, m in RUNS]

    return scenario, plants, controllers


def _compare(scalar, batched, label: str) -> None:
    for run, (one, other) in enumerate(zip(scalar, batched)):
        where = f"{label}, run {run} ({RUNS[run][0]})"
        for signal in ("q", "v", "tau", "payload_mass", "q_ref"):
            np.testing.assert_allclose(
                getattr(other, signal),
                getattr(one, signal),
                rtol=0,
                atol=ATOL,
                err_msg=f"{signal}, {where}",
            )
        assert set(other.gains) == set(one.gains), where
        for name in one.gains:
            np.testing.assert_allclose(
                other.gains[name], one.gains[name], rtol=0, atol=ATOL, err_msg=f"{name}, {where}"
            )


def test_sampled_mode_equals_scalar_path(robot):
    scenario, plants, controllers = _case(robot, "paper-exp", 0.4)
    scalar = [simulate(scenario, c, plant=p) for c, p in zip(controllers(), plants)]
    batch = simulate_batch(scenario, controllers(), plants=plants)
    assert not batch.diverged.any()
    _compare(scalar, batch.results, "sampled")
    # The adaptation did act, so the gains comparison is not trivial.
    gains = scalar[4].gains["k1"]
    assert np.any(gains[-1] != gains[0])


@pytest.mark.parametrize("method", ["dp45", "rk4"])
def test_continuous_mode_equals_scalar_path(robot, method):
    # 0.25 s from the vertical pose at t = 0, where the adaptive steps are shortest.
    scenario, plants, controllers = _case(robot, "paper-sim", 0.25 if method == "dp45" else 0.05)

    def integrator():
        if method == "rk4":
            return FixedStepRK4(5e-5)
        return integrator_from_table(scenario.integrator)

    scalar, accepted, rejected = [], [], []
    for controller, plant in zip(controllers(), plants):
        used = integrator()
        scalar.append(simulate(scenario, controller, plant=plant, integrator=used))
        accepted.append(used.stats.accepted)
        rejected.append(used.stats.rejected)
    batch = simulate_batch(scenario, controllers(), plants=plants, integrator=integrator())
    assert not batch.diverged.any()
    _compare(scalar, batch.results, method)
    # Masked lockstep: every run took exactly its own step-size sequence.
    np.testing.assert_array_equal(batch.accepted, accepted, err_msg="accepted steps")
    np.testing.assert_array_equal(batch.rejected, rejected, err_msg="rejected steps")
    if method == "dp45":
        assert len(set(accepted)) > 1, "runs should need different step counts"


def test_a_diverging_run_does_not_stop_the_others(robot):
    # K dt / M_11 = 500 * 1e-3 / 0.05 > 2: the sampled loop is unstable (simulator docstring).
    scenario = dataclasses.replace(load_scenario("paper-exp"), duration=0.1)

    def runs():
        return [
            make_controller("smc", robot, scenario.dt, robust_gain=500.0),
            make_controller("pd", robot, scenario.dt),
        ]

    with pytest.raises(SimulationDivergedError) as scalar_error:
        simulate(scenario, runs()[0])
    alone = simulate(scenario, runs()[1])
    batch = simulate_batch(scenario, runs())
    error = batch.errors[0]
    assert isinstance(error, SimulationDivergedError)
    assert error.time == scalar_error.value.time and error.joint == scalar_error.value.joint
    assert batch.errors[1] is None
    np.testing.assert_allclose(batch.results[1].q, alone.q, rtol=0, atol=ATOL)
    row = round(error.time / scenario.dt)
    assert np.all(np.isnan(batch.results[0].q[row + 1 :]))


def test_runs_group_by_class_and_nominal_model(robot):
    nominal = robot.with_payload(0.5)
    controllers = [
        make_controller("smc", robot, 1e-3),
        make_controller("smc", load_robot(), 1e-3),  # an equal model, another object
        make_controller("smc", nominal, 1e-3),
        make_controller("pd", robot, 1e-3),
    ]
    laws = batch_controllers(controllers)
    assert [law.runs.tolist() for law in laws] == [[0, 1], [2], [3]]


def test_unsupported_controller_is_refused(robot):
    scenario = dataclasses.replace(load_scenario("paper-exp"), duration=0.01)
    with pytest.raises(ConfigurationError, match="No batched law"):
        simulate_batch(scenario, [make_controller("nnsmc_fd", robot, scenario.dt)])
    with pytest.raises(ConfigurationError, match="dt="):
        simulate_batch(scenario, [make_controller("pd", robot, 2e-3)])
