"""The numbers of ``docs/guides/hydraulic-bench.md``: the bench's measured properties.

The runs are NNSMC's and SMC's on ``paper-bench`` (20 s, payload at 10 s) on the kernel; the
balances with Pinocchio's generic dynamics, as ``tests/test_hydraulic_balances.py`` runs them; the
torque loop's frequency response on the blocked arm of the Python plant at ``q = (0, 20, 40) deg``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from nnsmc_pin.commands.pages import Section
from nnsmc_pin.commands.pages.numbers import Item, Quote, sci
from nnsmc_pin.metrics import tracking_metrics
from nnsmc_pin.plant.hydraulics.balances import energy_balance, oil_balance
from nnsmc_pin.plant.hydraulics.chamber import Oil
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.simulation.simulator import execute, execute_many
from nnsmc_pin.studies.bench_modes import LOOP_MODES, in_mode
from nnsmc_pin.studies.experiment import controller_run
from nnsmc_pin.studies.scenario_edits import every_element_on

Q_MID = np.deg2rad([0.0, 20.0, 40.0])
"""The arm's pose of the frequency responses [rad]."""


def _bench(mode: str = "torque", elements: bool = False) -> Scenario:
    scenario = in_mode(load_scenario("paper-bench"), mode)
    hydraulics = scenario.hydraulics
    assert hydraulics is not None
    if elements:
        hydraulics = every_element_on(hydraulics)
    return dataclasses.replace(scenario, hydraulics=hydraulics, dynamics="pinocchio")


def balances() -> list[Item]:
    """NNSMC's saturating run: oil and energy balances, pressures, the spool's overshoot."""
    cases = [(mode, elements) for mode in LOOP_MODES for elements in (False, True)]
    # NNSMC diverges in direct mode with every element on (tests/test_hydraulic_balances.py).
    names = ["smc" if case == ("direct", True) else "nnsmc" for case in cases]
    specs = [controller_run(_bench(*case), name) for case, name in zip(cases, names, strict=True)]
    outcomes = execute_many(specs, "native")
    energy, oil, spool = {}, {}, {}
    for case, spec, result in zip(cases, specs, outcomes, strict=True):
        if isinstance(result, Exception):
            raise result
        plant: Any = spec.plant  # the bench's HydraulicPlant
        start, end = (plant.stored_energy(plant.logged_state(result, row)) for row in (0, -1))
        energy[case] = energy_balance(result.signals, start, end)
        oil[case] = float(oil_balance(result.signals).relative_error.max())
        spool[case] = float(np.abs(result.signals["spool"]).max())
    default = outcomes[cases.index(("torque", False))]
    assert not isinstance(default, Exception)
    p = np.concatenate([default.signals["p_a"], default.signals["p_b"]])
    supply = default.signals["supply"][:, 0]
    errors = [e.relative_error for e in energy.values()]
    source = "NNSMC on paper-bench, 20 s, kernel, dynamics = 'pinocchio'"
    base = energy["torque", False]
    return [
        Quote("closes to {} of the oil through it", (sci(oil["torque", False]),), source=source),
        Quote("energy delivered by the pump ({} kJ)", (f"{base.delivered / 1e3:.1f}",), source=source),
        Quote(
            "closes to {} ({} J; test: 1e-4) in the torque loop, and to {}-{} over the loop modes",
            (
                sci(base.relative_error),
                f"{base.relative_error * base.delivered:.3f}",
                sci(min(errors)),
                sci(max(errors)),
            ),
            source=source,
        ),
        Quote(
            "chamber pressures | {} to {} bar",
            (f"{p.min() / 1e5:.2f}", f"{p.max() / 1e5:.1f}"),
            source=source,
        ),
        Quote(
            "the supply {}-{} bar",
            (f"{supply.min() / 1e5:.1f}", f"{supply.max() / 1e5:.1f}"),
            source=source,
        ),
        Quote("the spool overshoots its end to {}", (f"{max(spool.values()):.2f}",), source=source),
    ]


def air() -> list[Item]:
    """The oil's effective bulk modulus with its air, against the liquid's; and the air's cap."""
    from nnsmc_pin.plant.hydraulics import load_hydraulic_parameters

    fluid = load_hydraulic_parameters().fluid
    oil = Oil.of(fluid)
    stiff = dataclasses.replace(oil, bulk_modulus=math.inf)

    def modulus(o: Oil, p: float, h: float = 1.0) -> float:
        sigma = float(o.specific_volume(np.array(p)))
        slope = float(o.specific_volume(np.array(p + h)) - o.specific_volume(np.array(p - h))) / (2 * h)
        return -sigma / slope

    ratio = [modulus(oil, p) / oil.bulk_modulus for p in (0.0, 30e5, 50e5)]
    source = "nnsmc_pin.plant.hydraulics.chamber.Oil of bench.toml (0.5 % air)"
    return [
        Quote(
            "| 1/{} of the liquid's at 1 atm, {} at 30 bar, {} at 50 bar",
            (f"{1 / ratio[0]:.0f}", f"{ratio[1]:.2f}", f"{ratio[2]:.2f}"),
            source=source,
        ),
        Quote(
            "keeps the effective bulk modulus at {} Pa at 50 bar ({} at 105 bar)",
            (sci(modulus(stiff, 50e5, 1e2), 2), sci(modulus(stiff, 105e5, 1e2), 0)),
            source=source + ", the liquid infinitely stiff",
        ),
    ]


def frequency_response() -> list[Item]:
    """The torque loop's -3 dB bandwidth per joint and its gain and phase at 20 Hz."""
    from nnsmc_pin.model.robot import load_robot
    from nnsmc_pin.plant.hydraulics import HydraulicPlant, load_hydraulic_parameters
    from nnsmc_pin.plant.hydraulics.bandwidth import bandwidth_3db, sine_response

    parameters = load_hydraulic_parameters()
    plant = HydraulicPlant(load_robot("manipulator_3dof"), parameters)
    design = parameters.inner_loop.force_bandwidth  # [Hz] in the parameters (20 Hz)
    bandwidths = [bandwidth_3db(plant, Q_MID, j, low=20.0, high=60.0, tolerance=0.005) for j in range(3)]
    at_design = [sine_response(plant, Q_MID, j, design) for j in range(3)]
    gains = [abs(r) for r in at_design]
    phases = [math.degrees(np.angle(r)) for r in at_design]
    source = "bandwidth_3db and sine_response, 0.2 N m sinusoids, blocked arm at q = (0, 20, 40) deg"
    return [
        Quote(
            "| {}, {}, {} Hz; at 20 Hz gain {}-{}, phase {} to {} deg",
            (
                *(f"{b:.1f}" for b in bandwidths),
                f"{min(gains):.3f}",
                f"{max(gains):.3f}",
                f"{max(phases):.0f}",
                f"{min(phases):.0f}",
            ),
            source=source,
        ),
    ]


def sampled_loop() -> list[Item]:
    """SMC with the torque loop sampled at 5 kHz (0.1 bar noise, T_i = 0.05 s) against the analog one."""
    bench = load_scenario("paper-bench")
    hydraulics = bench.hydraulics
    assert hydraulics is not None
    loop = dataclasses.replace(
        hydraulics.inner_loop, rate=5000.0, pressure_noise=1e4, integral_time=0.05
    )
    sampled = dataclasses.replace(bench, hydraulics=dataclasses.replace(hydraulics, inner_loop=loop))
    runs = [execute(controller_run(s, "smc"), "native") for s in (sampled, bench)]
    rmse = [tracking_metrics(r).rmse for r in runs]
    source = "SMC on paper-bench, 20 s, kernel, generated dynamics: RMSE over the whole run"
    return [
        Quote(
            "({} / {} / {} deg against {} / {} / {} with the analog loop, RMSE over the whole run",
            tuple(f"{math.degrees(v):.3f}" for r in rmse for v in r),
            source=source,
        ),
    ]


SECTIONS = {
    "balances": Section(balances),
    "air": Section(air),
    "frequency_response": Section(frequency_response, long=True),
    "sampled_loop": Section(sampled_loop),
}
"""The page's sections."""
