"""Taking a controller out of the simulator: a real-time controller step.

:class:`ControllerStep` is the Python engine's step over a Python controller, the specification
(:mod:`nnsmc_pin.controllers.controller_step`, with its guards and state: a controller-level
concept, re-exported here); :class:`CompiledStep` is the kernel's
(``src/cpp/nnsmc/controllers/controller_step.hpp``), which allocates nothing and throws nothing in
``step``, ``command`` and ``adapt``, for a 1 kHz loop. Both take one control period
at a time in the simulator's sampled-loop order, guard their inputs, limit their torque and send
a safe command on a fault without touching the adapted state. The guide is
``docs/guides/realtime_step.md``.

The same step runs without Python in a user's C++: :func:`export_step` writes its record to a
file that ``nnsmc::load_record`` of the installed C++ library reads (:func:`export_run` a run's,
for the kernel's plant), and :func:`cmake_dir` is the folder that ``find_package(nnsmc_pin)``
reads (``python -m nnsmc_pin --cmake-dir``).
"""

from nnsmc_pin.controllers.controller_step import (
    ControllerStep,
    SafeCommand,
    StepCounters,
    StepStatus,
    faulted,
)
from nnsmc_pin.controllers.step_guards import InputGuards
from nnsmc_pin.controllers.step_state import controller_state, restore_controller
from nnsmc_pin.realtime.compiled_step import (
    CompiledStep,
    ControllerStepSpec,
    ScenarioStep,
    scenario_step,
    scenario_step_spec,
    step_spec,
)
from nnsmc_pin.realtime.record_file import (
    export_run,
    export_step,
    load_run_spec,
    load_step_spec,
    record_kind,
)
from nnsmc_pin.resources import cmake_dir, include_dir

__all__ = [
    "CompiledStep",
    "ControllerStep",
    "ControllerStepSpec",
    "InputGuards",
    "SafeCommand",
    "ScenarioStep",
    "StepCounters",
    "StepStatus",
    "cmake_dir",
    "controller_state",
    "export_run",
    "export_step",
    "faulted",
    "include_dir",
    "load_run_spec",
    "load_step_spec",
    "record_kind",
    "restore_controller",
    "scenario_step",
    "scenario_step_spec",
    "step_spec",
]
