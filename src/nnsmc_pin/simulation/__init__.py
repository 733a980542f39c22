"""Closed-loop simulation: scenarios, the two engines and their results.

The layer above the controllers: :func:`simulate` runs one controller on the true plant of a
:class:`Scenario` (:mod:`nnsmc_pin.plant`), on the compiled kernel or the Python loop;
:func:`execute_many` runs many at once. The studies that use it are in :mod:`nnsmc_pin.studies`.
"""

from nnsmc_pin.simulation.resolved_run import DivergenceLimits, SimulationSpec, build_plant, resolve_run
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.scenario import Scenario, bundled_scenarios, load_scenario
from nnsmc_pin.simulation.scenario_schema import SIMULATION_MODES
from nnsmc_pin.simulation.simulator import ENGINES, execute, execute_many, simulate

__all__ = [
    "DivergenceLimits",
    "ENGINES",
    "SIMULATION_MODES",
    "Scenario",
    "SimulationResult",
    "SimulationSpec",
    "build_plant",
    "bundled_scenarios",
    "execute",
    "execute_many",
    "load_scenario",
    "resolve_run",
    "simulate",
]
