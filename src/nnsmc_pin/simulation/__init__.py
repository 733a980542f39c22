"""Closed-loop simulation: a run resolved from a scenario, the two engines and their results.

The layer above the controllers and the scenario files (:mod:`nnsmc_pin.scenario`):
:func:`simulate` runs one controller on the true plant (:mod:`nnsmc_pin.plant`) of a scenario, on
the compiled kernel or the Python loop; :func:`execute_many` runs many at once. The studies that
use it are in :mod:`nnsmc_pin.studies`.
"""

from nnsmc_pin.simulation.model_terms import DynamicsTerms, dynamics_terms
from nnsmc_pin.simulation.resolved_run import DivergenceLimits, SimulationSpec, build_plant, resolve_run
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import ENGINES, execute, execute_many, simulate

__all__ = [
    "DivergenceLimits",
    "DynamicsTerms",
    "ENGINES",
    "SimulationResult",
    "SimulationSpec",
    "build_plant",
    "dynamics_terms",
    "execute",
    "execute_many",
    "resolve_run",
    "simulate",
]
