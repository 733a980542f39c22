"""Closed-loop simulation: scenarios, the true plant, integrators, the simulator and results.

The layer above the controllers: :func:`simulate` runs one controller on the true :class:`Plant` of a
:class:`Scenario` (on the compiled kernel or the Python loop), :func:`execute_many` many at once,
:func:`run_comparison` the paper's set.
"""

from nnsmc_pin.simulation.experiment import controller_options, run_comparison, run_controller
from nnsmc_pin.simulation.integrators import (
    DormandPrince45,
    FixedStepRK4,
    IntegrationStats,
    Integrator,
    integrate,
    integrator_from_table,
    rk4_step,
)
from nnsmc_pin.simulation.measurement import (
    PAPER_ENCODER_COUNTS,
    MeasurementModel,
    Sensor,
    measurement_from_table,
)
from nnsmc_pin.simulation.plant import JointFriction, PayloadSchedule, Plant
from nnsmc_pin.simulation.resolved_run import DivergenceLimits, SimulationSpec, build_plant, resolve_run
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.scenario import Scenario, bundled_scenarios, load_scenario
from nnsmc_pin.simulation.scenario_schema import SIMULATION_MODES
from nnsmc_pin.simulation.sensitivity_study import (
    SensitivityComparison,
    SensitivityScore,
    compare_sensitivities,
)
from nnsmc_pin.simulation.simulator import ENGINES, execute, execute_many, simulate

__all__ = [
    "DivergenceLimits",
    "DormandPrince45",
    "ENGINES",
    "FixedStepRK4",
    "IntegrationStats",
    "Integrator",
    "JointFriction",
    "MeasurementModel",
    "PAPER_ENCODER_COUNTS",
    "PayloadSchedule",
    "Plant",
    "SIMULATION_MODES",
    "Scenario",
    "SensitivityComparison",
    "SensitivityScore",
    "Sensor",
    "SimulationResult",
    "SimulationSpec",
    "build_plant",
    "bundled_scenarios",
    "compare_sensitivities",
    "controller_options",
    "execute",
    "execute_many",
    "integrate",
    "integrator_from_table",
    "load_scenario",
    "measurement_from_table",
    "resolve_run",
    "rk4_step",
    "run_comparison",
    "run_controller",
    "simulate",
]
