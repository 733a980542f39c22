"""Taking a controller out of the simulator: the controller step, the plant link, the loop.

* The step: :class:`ControllerStep` is the Python engine's step over a Python controller, the
  specification (:mod:`nnsmc_pin.controllers.controller_step`, a controller-level concept re-exported
  here); :class:`CompiledStep` is the kernel's (``src/cpp/nnsmc/controllers/controller_step.hpp``),
  which allocates nothing and throws nothing in ``step``, ``command`` and ``adapt``. Both take one
  control period at a time in the simulator's sampled-loop order, guard their inputs, limit their
  torque and send a safe command on a fault without touching the adapted state.
* The link: :mod:`.frames` is its binary frame format in Python, :mod:`.plant_link` its transports
  (shared memory, UDP on localhost, in-process), :mod:`.plant_server` a scenario's plant served over a
  link in lockstep (bit for bit the simulator's sampled run) or in real time, with a watchdog.
* The loop: :func:`run_loop` runs a compiled step against a plant at a fixed period
  (:mod:`.loop_runner`), with the controller's watchdog, its timing statistics and an
  allocation-free log read back by :func:`read_loop_log`.

The guides: ``docs/guides/realtime_step.md`` (the step) and ``docs/guides/arm.md`` (taking a
controller to an arm).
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
from nnsmc_pin.realtime.frames import (
    CommandFlag,
    CommandFrame,
    FrameCheck,
    SensorFlag,
    SensorFrame,
    decode_command,
    decode_sensor,
    encode_command,
    encode_sensor,
)
from nnsmc_pin.realtime.latency import LatencySummary
from nnsmc_pin.realtime.loop_log import read_loop_log, read_loop_rows
from nnsmc_pin.realtime.loop_runner import LoopEnd, LoopReport, LoopSpec, run_loop
from nnsmc_pin.realtime.plant_link import (
    ControllerLink,
    InProcessLink,
    PlantLink,
    controller_link,
    plant_link,
)
from nnsmc_pin.realtime.plant_server import (
    PlantServerResult,
    PlantServerSpec,
    ServeEnd,
    ServeMode,
    plant_run,
    serve_plant,
    server_spec,
)
from nnsmc_pin.realtime.realtime_session import RealtimeGrants, RealtimeRequest
from nnsmc_pin.realtime.record_file import (
    export_run,
    export_step,
    load_run_spec,
    load_step_spec,
    record_kind,
)
from nnsmc_pin.resources import cmake_dir, include_dir

__all__ = [
    "CommandFlag",
    "CommandFrame",
    "CompiledStep",
    "ControllerLink",
    "ControllerStep",
    "ControllerStepSpec",
    "FrameCheck",
    "InProcessLink",
    "InputGuards",
    "LatencySummary",
    "LoopEnd",
    "LoopReport",
    "LoopSpec",
    "PlantLink",
    "PlantServerResult",
    "PlantServerSpec",
    "RealtimeGrants",
    "RealtimeRequest",
    "SafeCommand",
    "ScenarioStep",
    "SensorFlag",
    "SensorFrame",
    "ServeEnd",
    "ServeMode",
    "StepCounters",
    "StepStatus",
    "cmake_dir",
    "controller_link",
    "controller_state",
    "decode_command",
    "decode_sensor",
    "encode_command",
    "encode_sensor",
    "export_run",
    "export_step",
    "faulted",
    "include_dir",
    "load_run_spec",
    "load_step_spec",
    "plant_link",
    "plant_run",
    "read_loop_log",
    "read_loop_rows",
    "record_kind",
    "restore_controller",
    "run_loop",
    "scenario_step",
    "scenario_step_spec",
    "serve_plant",
    "server_spec",
    "step_spec",
]
