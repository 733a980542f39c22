"""The hydraulic bench (issue 10): checks of the plant against physics that could fail."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.cylinder import HydraulicCylinder
from nnsmc_pin.model.params import ManipulatorParams
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.simulation.experiment import controller_run
from nnsmc_pin.simulation.hydraulics import HydraulicPlant, load_hydraulic_parameters
from nnsmc_pin.simulation.hydraulics.bandwidth import torque_bandwidth
from nnsmc_pin.simulation.native import unsupported
from nnsmc_pin.simulation.plant import JointFriction, PayloadSchedule
from nnsmc_pin.simulation.scenario import load_scenario
from nnsmc_pin.simulation.simulator import execute

Q_MID = np.deg2rad([0.0, 20.0, 40.0])


@pytest.fixture(scope="module")
def robot():
    return load_robot("manipulator_3dof")


@pytest.fixture(scope="module")
def parameters():
    return load_hydraulic_parameters()


class _CentredValve:
    """An inner loop that always commands the valve to its centre."""

    def command(self, *args):
        return np.zeros(3)


def _rk4_with_quadrature(plant, x, tau_ref, quadrature, h, steps):
    """RK4 over the state augmented with ``quadrature(x) -> rate`` integrals."""
    n = x.size

    def f(z):
        return np.concatenate((plant.rhs(z[:n], tau_ref), quadrature(z[:n])))

    z = np.concatenate((x, np.zeros(quadrature(x).size)))
    for _ in range(steps):
        k1 = f(z)
        k2 = f(z + 0.5 * h * k1)
        k3 = f(z + 0.5 * h * k2)
        k4 = f(z + h * k3)
        z = z + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return z[:n], z[n:]


def test_cylinder_kinematics_is_eq_3_4(parameters, robot):
    plant = HydraulicPlant(robot, parameters)
    cylinder = HydraulicCylinder.from_params(ManipulatorParams())
    for q3 in np.linspace(0.1, cylinder.q3_max - 0.1, 7):
        y, jacobian = plant.drives[2].kinematics(q3)
        np.testing.assert_allclose(
            [y, jacobian],
            [cylinder.position(q3), cylinder.jacobian(q3)],
            rtol=1e-12,
            err_msg=f"q3 = {q3}",
        )


def test_blocked_piston_pressure_rises_at_beta_over_v_times_flow(parameters, robot):
    plant = HydraulicPlant(robot, parameters)
    plant.reset(Q_MID, np.zeros(3))
    q, v, p_a, p_b, x_v, _ = plant.split(plant.state)
    p_a[:] = 3.0e6  # 70 bar across the open edge: far above the laminar transition
    p_b[:] = 6.0e6
    x_v[:] = 0.4
    terms = plant.terms(plant.state, np.zeros(3))
    valve, fluid = parameters.valve, parameters.fluid
    k_v = valve.rated_flow / math.sqrt(valve.rated_pressure_drop)
    flow = k_v * 0.4 * math.sqrt(fluid.supply_pressure - 3.0e6)
    leak = np.array([a.leakage for a in parameters.actuators]) * (3.0e6 - 6.0e6)
    expected = fluid.bulk_modulus / terms.volume_a * (flow - leak)
    # regularized sqrt: relative error (dp_tr / dp)^2 / 4 = 5e-5 at 70 bar
    np.testing.assert_allclose(terms.p_a_rate, expected, rtol=1e-4, err_msg="p_a' != beta/V Q")


def test_centred_valve_holds_against_gravity_with_the_chamber_stiffness(parameters, robot):
    """Load 0.5 kg onto the arm with centred valves and no leakage: it settles where the oil
    springs ``beta (A_a^2/V_a + A_b^2/V_b) J^2`` (plus gravity's own stiffness) balance the load."""
    tight = dataclasses.replace(
        parameters,
        actuators=tuple(dataclasses.replace(a, leakage=0.0) for a in parameters.actuators),
    )
    damping = JointFriction(np.array([5.0, 200.0, 20.0]), np.zeros(3))
    plant = HydraulicPlant(robot, tight, PayloadSchedule([0.0], [0.5]), damping)
    plant.inner_loop = _CentredValve()
    plant.load_payload(0.0)
    gravity_before = pin.computeGeneralizedGravity(plant.model, plant._data, Q_MID).copy()
    plant.reset(Q_MID, np.zeros(3), gravity_before)
    plant.load_payload(0.5)
    gravity_after = pin.computeGeneralizedGravity(plant.model, plant._data, Q_MID).copy()
    dgdq = np.column_stack(
        [
            (
                pin.computeGeneralizedGravity(plant.model, plant._data, Q_MID + 1e-6 * e).copy()
                - pin.computeGeneralizedGravity(plant.model, plant._data, Q_MID - 1e-6 * e).copy()
            )
            / 2e-6
            for e in np.eye(3)
        ]
    )
    stiffness = np.diag(plant.chamber_stiffness(Q_MID))
    predicted = np.linalg.solve(stiffness + dgdq, gravity_before - gravity_after)
    for _ in range(3000):
        q, v = plant.advance(1e-3, 2)
    np.testing.assert_allclose(v, 0.0, atol=1e-6, err_msg="the arm has not settled")
    # linear prediction; the chambers' volume change over the deflection is < 1 %
    np.testing.assert_allclose(q - Q_MID, predicted, rtol=0.02, atol=1e-7, err_msg="deflection")
    assert np.abs(q[1] - Q_MID[1]) > 1e-4  # not vacuous: joint 2 moves 0.33 mrad


def _moving_plant(robot, parameters):
    plant = HydraulicPlant(robot, parameters)
    plant.reset(Q_MID, np.array([0.3, -0.2, 0.4]))
    return plant, plant.tau_ref + np.array([1.0, 8.0, -2.0])


def test_mass_conservation(parameters, robot):
    """The oil flowing into the chambers equals the change of the stored oil."""
    plant, tau_ref = _moving_plant(robot, parameters)
    fluid = parameters.fluid

    def mass_flow(x):
        terms = plant.terms(x, tau_ref)
        _, _, p_a, p_b, _, _ = plant.split(x)
        rho_a = fluid.density * np.exp(p_a / fluid.bulk_modulus)
        rho_b = fluid.density * np.exp(p_b / fluid.bulk_modulus)
        net = rho_a * (terms.flow_a - terms.leakage) + rho_b * (terms.flow_b + terms.leakage)
        return np.array([net.sum(), np.abs(net).sum()])

    before = plant.stored_oil()
    x, (inflow, gross) = _rk4_with_quadrature(plant, plant.state, tau_ref, mass_flow, 1e-4, 3000)
    _, _, p_a, p_b, _, _ = plant.split(x)
    inside = (p_a > fluid.tank_pressure) & (p_a < fluid.supply_pressure)
    assert inside.all() and ((p_b > fluid.tank_pressure) & (p_b < fluid.supply_pressure)).all()
    after = plant.stored_oil(x)
    assert gross > 1e-4  # kg moved: the check is not vacuous
    np.testing.assert_allclose(
        after - before, inflow, rtol=0, atol=1e-9 * gross + 1e-12, err_msg="oil stored vs oil in"
    )


def test_energy_balance(parameters, robot):
    """Hydraulic power in = d(kinetic + potential)/dt + leakage loss + compression power - the
    power of the end stops (joint 3 reaches its stop in this run)."""
    plant, tau_ref = _moving_plant(robot, parameters)
    beta = parameters.fluid.bulk_modulus

    def powers(x):
        terms = plant.terms(x, tau_ref)
        _, _, p_a, p_b, _, _ = plant.split(x)
        hydraulic = (p_a * terms.flow_a + p_b * terms.flow_b).sum()
        leakage = (terms.leakage * (p_a - p_b)).sum()
        compression = (
            terms.volume_a * p_a * terms.p_a_rate + terms.volume_b * p_b * terms.p_b_rate
        ).sum() / beta
        return np.array([hydraulic, leakage, compression, terms.stop_torque @ x[3:6]])

    kinetic0, potential0 = plant.energy(plant.state[:3], plant.state[3:6])
    x, (hydraulic, leakage, compression, stops) = _rk4_with_quadrature(
        plant, plant.state, tau_ref, powers, 1e-4, 3000
    )
    kinetic1, potential1 = plant.energy(x[:3], x[3:6])
    mechanical = kinetic1 + potential1 - kinetic0 - potential0
    assert abs(mechanical) > 0.1  # J: the arm did work
    # RK4 at 0.1 ms over the inner loop's kinks (branch switches of the flow inverse): 1e-3
    np.testing.assert_allclose(
        hydraulic, mechanical + leakage + compression - stops, rtol=1e-3, err_msg="energy balance"
    )


def test_torque_loop_bandwidth_near_its_design(parameters, robot):
    plant = HydraulicPlant(robot, parameters)
    design = parameters.inner_loop.force_bandwidth
    for joint, step in ((0, 1.0), (1, 5.0), (2, 2.0)):
        measured = torque_bandwidth(plant, Q_MID, joint, step)
        # the spool's lag only slows the first-order design loop, by < 20 % at omega_v = 4 omega_f
        assert 0.8 * design < measured <= 1.05 * design, (joint, measured)


def test_native_refuses_the_hydraulic_plant_and_auto_falls_back():
    scenario = load_scenario("paper-bench")
    spec = controller_run(scenario, "pd", duration=0.01)
    assert unsupported(spec) == "the hydraulic plant is not in the kernel yet"
    with pytest.raises(ConfigurationError, match="hydraulic plant is not in the kernel yet"):
        execute(spec, "native")
    result = execute(controller_run(scenario, "pd", duration=0.01), "auto")
    assert {"p_a", "p_b", "spool"} <= set(result.signals)


@pytest.mark.slow
def test_stiff_fast_limit_approaches_the_torque_source():
    """Scaling beta, the valve and force-loop bandwidths by s, the bench tends to paper-exp."""
    bench, source = load_scenario("paper-bench"), load_scenario("paper-exp")
    reference = execute(
        dataclasses.replace(controller_run(source, "smc", duration=0.3), measurement=None),
        "python",
    )
    errors = []
    for scale in (1.0, 4.0, 16.0):
        hydraulics = bench.hydraulics.scaled(scale, scale, scale)
        hydraulics = dataclasses.replace(hydraulics, substeps=max(2, int(2 * scale)))
        scenario = dataclasses.replace(bench, hydraulics=hydraulics, measurement=None)
        result = execute(controller_run(scenario, "smc", duration=0.3), "python")
        errors.append(float(np.abs(result.q - reference.q).max()))
    assert errors[0] > errors[1] > errors[2], errors
    assert errors[2] < 0.25 * errors[0], errors
