"""The bench's physics at its rails (issue 17 §1): the oil's equation of state, the supply, and
oil and energy balances that close on a saturating run in both engines."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nnsmc_pin.plant.hydraulics import load_hydraulic_parameters, supply
from nnsmc_pin.plant.hydraulics.balances import energy_balance, oil_balance
from nnsmc_pin.plant.hydraulics.chamber import Oil
from nnsmc_pin.plant.hydraulics.parameters import ATMOSPHERIC_PRESSURE, SupplyParameters
from nnsmc_pin.scenario.scenario import load_scenario
from nnsmc_pin.simulation.simulator import execute
from nnsmc_pin.studies.experiment import controller_run
from nnsmc_pin.studies.scenario_edits import every_element_on

PRESSURES = np.unique(np.concatenate((np.linspace(-0.98e5, 1e6, 200), np.linspace(1e6, 2e7, 200))))


@pytest.fixture(scope="module")
def parameters():
    return load_hydraulic_parameters()


@pytest.fixture(scope="module", params=[0.0, 0.005, 0.05])
def oil(request, parameters):
    return Oil.of(dataclasses.replace(parameters.fluid, air_fraction=request.param))


def test_the_pressure_inverts_the_specific_volume(oil):
    ratio = oil.specific_volume(PRESSURES)
    np.testing.assert_allclose(
        oil.pressure(ratio),
        PRESSURES,
        rtol=1e-9,
        atol=1e-3,
        err_msg=f"pressure(specific_volume(p)), air fraction {oil.air_fraction}",
    )
    assert np.all(np.diff(ratio) < 0.0)  # the oil is compressed by pressure, never expanded


def test_the_pressure_stops_at_the_vapour_pressure(oil):
    """A chamber stretched beyond its oil holds vapour at ``p_v``: continuous, never below."""
    at_vapour = oil.specific_volume(np.array(oil.vapour_pressure))
    stretched = oil.pressure(at_vapour * np.array([1.0 + 1e-12, 1.1, 3.0, 100.0]))
    np.testing.assert_allclose(
        stretched,
        oil.vapour_pressure,
        rtol=0,
        atol=1e-3,
        err_msg=f"stretched chamber pressure, air fraction {oil.air_fraction}",
    )
    just_inside = oil.pressure(at_vapour * (1.0 - 1e-9))
    assert oil.vapour_pressure < just_inside < oil.vapour_pressure + 1e3


def test_the_bulk_modulus_is_the_specific_volumes_slope(oil):
    step = 1e-5 * (PRESSURES + ATMOSPHERIC_PRESSURE)  # the air's curvature grows at low pressure
    slope = (oil.specific_volume(PRESSURES + step) - oil.specific_volume(PRESSURES - step)) / (2 * step)
    expected = -oil.specific_volume(PRESSURES) / slope
    np.testing.assert_allclose(
        oil.bulk_modulus_at(PRESSURES),
        expected,
        rtol=1e-6,
        err_msg=f"bulk modulus against -sigma / (dsigma/dp), air fraction {oil.air_fraction}",
    )
    # air softens the oil most at low pressure: with 0.5 % air 1/35 of the liquid's at 1 atm,
    # 2 % below it at 50 bar
    if oil.air_fraction == 0.005:
        assert 0.025 < oil.bulk_modulus_at(np.array(0.0)) / oil.bulk_modulus < 0.035
        assert 0.975 < oil.bulk_modulus_at(np.array(5e6)) / oil.bulk_modulus < 0.985


def test_the_stored_energy_is_the_pressure_volume_work(oil):
    """``de/dp = -p dsigma/dp`` (gauge): a unit content stores the work that compressed it."""
    step = 1e-5 * (PRESSURES + ATMOSPHERIC_PRESSURE)
    de = (oil.energy(PRESSURES + step) - oil.energy(PRESSURES - step)) / (2 * step)
    dsigma = (oil.specific_volume(PRESSURES + step) - oil.specific_volume(PRESSURES - step)) / (2 * step)
    np.testing.assert_allclose(
        de,
        -PRESSURES * dsigma,
        rtol=1e-5,
        atol=1e-12,
        err_msg=f"de/dp against -p dsigma/dp, air fraction {oil.air_fraction}",
    )
    assert oil.energy(np.array(0.0)) == 0.0


@pytest.fixture(scope="module")
def supply_spec(parameters):
    return supply.supply_spec(parameters.supply, parameters.fluid)


def test_the_supply_capacitance_is_its_contents_slope(parameters, supply_spec):
    oil = Oil.of(parameters.fluid)
    for p in (2e6, 5.9e6, 6.1e6, 1.0e7, 1.05e7):  # below and above the pre-charge
        step = 100.0
        slope = (
            supply.content(supply_spec, oil, p + step) - supply.content(supply_spec, oil, p - step)
        ) / (2 * step)
        assert abs(supply.capacitance(supply_spec, oil, p) - slope) < 1e-6 * abs(slope), p


def test_the_gas_stores_the_work_the_oil_does_on_it(parameters, supply_spec):
    """``dE_g / dp = p dV_o / dp`` (gauge), for the adiabatic and the isothermal gas."""
    for exponent in (1.4, 1.0):
        spec = dataclasses.replace(supply_spec, accumulator_exponent=exponent)
        for p in (6.5e6, 1.0e7):
            step = 100.0

            def oil_volume(p):
                return spec.accumulator_volume - supply.gas_volume(spec, p)

            work = p * (oil_volume(p + step) - oil_volume(p - step)) / (2 * step)
            stored = (supply.gas_energy(spec, p + step) - supply.gas_energy(spec, p - step)) / (2 * step)
            assert abs(stored - work) < 1e-6 * abs(work), (exponent, p)
    assert supply.gas_energy(supply_spec, 5e6) == 0.0  # below the pre-charge: empty, nothing stored
    assert (
        supply_spec.accumulator_precharge
        == parameters.supply.accumulator_precharge + ATMOSPHERIC_PRESSURE
    )


def _saturating_run(
    engine, mode="torque", supply_model=None, duration=20.0, elements=False, name="nnsmc"
):
    """NNSMC on paper-bench, 20 s: its joint 3 drives its chambers onto the relief and check valves."""
    scenario = load_scenario("paper-bench")
    hydraulics = scenario.hydraulics
    hydraulics = dataclasses.replace(
        hydraulics, inner_loop=dataclasses.replace(hydraulics.inner_loop, mode=mode)
    )
    if elements:
        hydraulics = every_element_on(hydraulics)
    if supply_model is not None:
        hydraulics = dataclasses.replace(hydraulics, supply=supply_model)
    scenario = dataclasses.replace(scenario, hydraulics=hydraulics, dynamics="pinocchio")
    spec = controller_run(scenario, name, duration=duration)
    return execute(spec, engine), spec.plant


def _check_balances(result, plant):
    signals = result.signals
    oil = oil_balance(signals)
    assert oil.relative_error.max() < 1e-6, oil.relative_error
    start, end = (plant.stored_energy(plant.logged_state(result, row)) for row in (0, -1))
    energy = energy_balance(signals, start, end)
    assert energy.relative_error < 1e-4, energy
    return oil, energy


def _check_pressures(result, parameters):
    """Within the vapour pressure and the port reliefs' setting plus override, never held."""
    ports = parameters.port_valves
    low = parameters.fluid.vapour_pressure - ATMOSPHERIC_PRESSURE
    high = ports.relief_pressure + ports.relief_override
    for name in ("p_a", "p_b"):
        p = result.signals[name]
        assert p.min() >= low and p.max() <= high, (name, p.min(), p.max())


@pytest.mark.parametrize("engine", ["native", "python"])
def test_a_saturating_nnsmc_run_conserves_oil_and_energy(engine, parameters):
    """Issue 17's run: NNSMC's joint 3 sits on its rails. Every chamber's oil balance closes to
    1e-6 of the flow through it, the energy balance to 1e-4 of what the pump delivered, and the
    pressures stay between the vapour pressure and the reliefs' setting plus override."""
    result, plant = _saturating_run(engine)
    oil, energy = _check_balances(result, plant)
    _check_pressures(result, parameters)
    signals = result.signals
    # not vacuous: joint 3's reliefs and check valves pass oil, the pump's relief vents
    assert signals["oil_relief_a"][-1, 2] > 1e-6 and signals["oil_check_a"][-1, 2] > 1e-6
    assert signals["energy_relief_loss"][-1, 2] > 10.0
    assert energy.delivered > 1e4 and oil.through.min() > 0.0
    assert result.signals["p_a"][:, 2].max() > parameters.port_valves.relief_pressure  # it got there


def test_an_ideal_supply_balances_too(parameters):
    result, plant = _saturating_run("native", supply_model=SupplyParameters(), duration=5.0)
    _check_balances(result, plant)
    np.testing.assert_array_equal(
        result.signals["supply"][:, 0],
        parameters.fluid.supply_pressure,
        err_msg="an ideal supply holds the supply pressure",
    )


@pytest.mark.parametrize("mode", ["torque", "direct", "valve"])
@pytest.mark.parametrize("elements", [False, True])
def test_every_loop_mode_stays_within_its_physical_pressures(mode, elements, parameters):
    """In every loop mode, and with every element of the valve and the seals on (the underlapped
    valve's null flow passes all four edges). NNSMC, but SMC in direct mode with every element
    on, where NNSMC diverges at 4.9 s (its torque passes the run's 1e4 N m bound)."""
    name = "smc" if (mode, elements) == ("direct", True) else "nnsmc"
    result, plant = _saturating_run("native", mode=mode, elements=elements, name=name)
    _check_balances(result, plant)
    _check_pressures(result, parameters)
