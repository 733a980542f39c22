"""The plant server: a scenario's plant served over a plant link, in lockstep or in real time.

The kernel serves the plant half of a sampled run (``src/cpp/nnsmc/realtime/plant_server.hpp``): the
true plant (torque sources, or the hydraulic bench of ``paper-bench``) with the run's measurement model
and payload schedule, in the simulator's own order for the plant's side of a period
(``SampledPlant``, ``src/cpp/nnsmc/simulation/sampled_plant.hpp``). Per period k it sends sensor frame k,
holds a command and advances ``dt``:

* **lockstep** (:attr:`ServeMode.LOCKSTEP`): it waits for the command answering k. A controller in
  another process then reproduces ``simulate(..., mode="sampled", engine="native")`` bit for bit;
* **real time** (:attr:`ServeMode.REAL_TIME`): a fixed period on absolute deadlines
  (``clock_nanosleep`` on ``CLOCK_MONOTONIC``); the answer to k is awaited until half a period after
  k's deadline, else the newest command received is held. More than ``watchdog_periods`` periods
  without a new command (none, or one whose sequence does not advance) latch the safe state to the
  run's end, flagged in every later frame.

A command flagged SAFE holds the safe state for its period; one flagged STOP ends the run. The safe
state is the hydraulic plant's spools centred (:meth:`HydraulicPlant.hold_safe
<nnsmc_pin.plant.hydraulics.plant.HydraulicPlant.hold_safe>`: only leakage flows, the oil holds the
arm). Torque sources apply the controller's own safe torque (its gravity hold) when it asks; when the
watchdog latches, the controller is gone and they apply a damping brake ``tau = -brake v`` (clipped to
the actuator limits), with ``brake = 0`` by default: safe torque off, the stop function (IEC 61800-5-2
STO) every servo drive has, which removes the torque rather than command one from a state nobody
controls any more. A positive ``brake`` models the drive's dynamic braking, held over the period as a
command is, so it is stable for ``brake dt / M_ii < 2``.
"""

from __future__ import annotations

import enum
import threading
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.boundary import from_kernel, to_kernel
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.plant.hydraulics.plant import SIGNALS, HydraulicPlant, HydraulicState
from nnsmc_pin.realtime.plant_link import PlantLink
from nnsmc_pin.realtime.realtime_session import QUIET, RealtimeGrants, RealtimeRequest
from nnsmc_pin.scenario.scenario import Scenario
from nnsmc_pin.simulation.kernel_models import ModelParser
from nnsmc_pin.simulation.native import kernel_build
from nnsmc_pin.simulation.resolved_run import SimulationSpec, build_plant, resolve_run
from nnsmc_pin.simulation.result import SimulationResult, record_engine
from nnsmc_pin.simulation.run_log import RunLog, assemble_result
from nnsmc_pin.simulation.run_record import RunSpec, kernel_run
from nnsmc_pin.validation import check_scalar

Vector = NDArray[np.float64]

POLL_PERIOD = 0.05
"""Seconds between two looks at a running server (progress, Ctrl-C)."""

PLANT_SIDE_CONTROLLER = "pd"
"""The controller of the run record a server is built from: the server reads only the plant half."""


class ServeMode(enum.Enum):
    """How the plant keeps time (the kernel's ``ServeMode``)."""

    LOCKSTEP = "lockstep"
    REAL_TIME = "real_time"


class ServeEnd(enum.IntEnum):
    """Why a served run ended (the kernel's ``ServeEnd``)."""

    FINISHED = 0
    STOPPED = 1
    NO_COMMAND = 2
    FAULT = 3
    CANCELLED = 4


@dataclass(frozen=True)
class PlantServerSpec:
    """The kernel record of a served plant (``plant_server_spec.hpp``).

    Attributes:
        run: The run's record as the simulator gets it; its plant half is served.
        mode: Lockstep or real time.
        watchdog_periods: Real time: more periods than this without a new command latch the safe state.
        brake: Torque sources' damping brake when latched [N m s/rad]. Shape (n,).
        command_timeout: How long to wait for a command (lockstep: each; real time: the first) before
            the run ends [s]; 0 waits without bound.
        realtime: Real time: the requests for the serving thread (SCHED_FIFO, mlockall, CPU);
            :data:`~.realtime_session.QUIET` asks for none.
    """

    run: RunSpec
    mode: ServeMode
    watchdog_periods: int
    brake: Vector
    command_timeout: float
    realtime: RealtimeRequest = QUIET


@dataclass(frozen=True)
class PlantServerResult:
    """A served run: the plant's log as a result, and what the server counted.

    Attributes:
        result: The plant's log (true ``q``, ``v``, applied ``tau``, the command held as ``tau_cmd``,
            the measured state, the hydraulic signals), controller ``"remote"``, up to the last period
            served.
        end: Why the run ended.
        periods: Control periods served.
        safe_periods: Periods held in the safe state.
        safe_since: The period the watchdog latched the safe state at, or -1.
        watchdog_trips: 1 if the watchdog latched, else 0.
        stale_commands: Commands skipped: in lockstep another period's, in real time one not newer than
            the command held (the controller's sequence did not advance).
        missed_commands: Real time: periods whose own answer did not come in time.
        late_periods: Real time: periods whose work overran their deadline.
        max_lateness: Real time: the largest wake-up after a deadline [s].
        link: The plant end's counts (sent, send_failures, received, refused, timeouts).
        fault: The plant's failure in words, when ``end`` is FAULT, else "".
        realtime: Real time: what the operating system granted of the requests.
    """

    result: SimulationResult
    end: ServeEnd
    periods: int
    safe_periods: int
    safe_since: int
    watchdog_trips: int
    stale_commands: int
    missed_commands: int
    late_periods: int
    max_lateness: float
    link: dict[str, int]
    fault: str = ""
    realtime: RealtimeGrants = RealtimeGrants()


def plant_run(scenario: Scenario, duration: float | None = None) -> SimulationSpec:
    """The sampled run of ``scenario`` whose plant a server serves, as ``simulate`` resolves it.

    The run's controller (:data:`PLANT_SIDE_CONTROLLER`, the constructor's gains) is not served: the
    plant's side (its plant, measurement model, payload schedule, start state, timing and limits) does
    not depend on it.
    """
    robot = load_robot(scenario.robot)
    controller = make_controller(PLANT_SIDE_CONTROLLER, scenario.nominal_robot(robot), scenario.dt)
    return resolve_run(
        scenario, controller, plant=build_plant(scenario, robot), mode="sampled", duration=duration
    )


def server_spec(
    spec: SimulationSpec,
    mode: ServeMode = ServeMode.LOCKSTEP,
    watchdog_periods: int = 20,
    brake: ArrayLike | float = 0.0,
    command_timeout: float = 0.0,
    realtime: RealtimeRequest = QUIET,
) -> PlantServerSpec:
    """The kernel record that serves ``spec``'s plant (see :class:`PlantServerSpec`).

    Raises:
        ConfigurationError: ``spec`` is not sampled, or a bad watchdog, brake or timeout.
        KernelUnsupported: A part of the plant without a kernel twin.
    """
    if spec.timing.mode != "sampled":
        raise ConfigurationError(
            f"The plant server serves a sampled run; this one is {spec.timing.mode!r}: resolve it with "
            "mode='sampled' (plant_run does)."
        )
    check_scalar(watchdog_periods, "watchdog_periods", integer=True, minimum=1)
    check_scalar(command_timeout, "command_timeout", minimum=0.0, alternative="or 0 for no bound")
    n = spec.plant.nv
    b = np.broadcast_to(np.asarray(brake, dtype=float), (n,)).copy()
    if not (np.all(np.isfinite(b)) and np.all(b >= 0.0)):
        raise ConfigurationError(
            f"brake = {b} [N m s/rad] must be finite and >= 0 per joint (0: torque off)."
        )
    timeout = float(command_timeout)
    return PlantServerSpec(kernel_run(spec), mode, int(watchdog_periods), b, timeout, realtime)


def serve_plant(
    spec: SimulationSpec,
    link: PlantLink,
    mode: ServeMode = ServeMode.LOCKSTEP,
    *,
    watchdog_periods: int = 20,
    brake: ArrayLike | float = 0.0,
    command_timeout: float = 0.0,
    realtime: RealtimeRequest = QUIET,
    progress: Callable[[int], None] | None = None,
) -> PlantServerResult:
    """Serve ``spec``'s plant over ``link`` until the run ends (see the module docstring).

    The kernel serves in a background thread with the GIL released; this thread calls ``progress``
    with the periods served every :data:`POLL_PERIOD` and hears Ctrl-C (a KeyboardInterrupt), which
    ends the run as :attr:`ServeEnd.CANCELLED` within 50 ms: the plant sends its END frame, and the
    result holds the periods served.

    Raises:
        ConfigurationError: As :func:`server_spec`, or a run the kernel cannot serve.
    """
    record = server_spec(spec, mode, watchdog_periods, brake, command_timeout, realtime)
    native = to_kernel(record, link_kernel(), ModelParser(record.run.dynamics.value))
    tracker = link_kernel().BatchProgress()
    box: dict[str, Any] = {}
    finished = threading.Event()

    def work() -> None:
        try:
            box["output"] = link_kernel().serve_plant(native, link.end, tracker)
        except BaseException as e:  # noqa: BLE001 - re-raised in the calling thread
            box["error"] = e
        finally:
            finished.set()

    threading.Thread(target=work, name="nnsmc-plant-server", daemon=True).start()
    try:
        while not finished.wait(POLL_PERIOD):
            if progress is not None:
                progress(int(tracker.periods))
    except KeyboardInterrupt:  # the run ends CANCELLED, with the periods served
        tracker.cancel()  # the server ends at its next look, within 50 ms
        _wait(finished)
    except BaseException:  # an exception raised by the progress callback
        tracker.cancel()
        _wait(finished)
        raise
    if "error" in box:
        error = box["error"]
        if isinstance(error, ValueError):
            raise ConfigurationError(f"The plant server refused the run: {error}.") from error
        raise error
    return plant_result(spec, box["output"], record.run.dynamics.value)


def _wait(finished: threading.Event) -> None:
    """Wait for the server's thread, a second Ctrl-C notwithstanding (it is stopping already)."""
    while True:
        try:
            finished.wait()
            return
        except KeyboardInterrupt:
            continue


def link_kernel() -> Any:
    """The compiled kernel (the plant link's :func:`~.plant_link._kernel`)."""
    from nnsmc_pin.realtime.plant_link import _kernel

    return _kernel()


def plant_result(spec: SimulationSpec, output: Any, dynamics: str) -> PlantServerResult:
    """The :class:`PlantServerResult` of the kernel's ``PlantServerOutput``, the plant left as served."""
    log_out = output.log
    rows = int(log_out.rows)
    measured = spec.measurement is not None
    log = RunLog(
        np.array(log_out.q)[:rows],
        np.array(log_out.v)[:rows],
        np.array(log_out.tau)[:rows],
        np.array(log_out.tau_cmd)[:rows],
        np.array(log_out.q_read)[:rows] if measured else None,
        np.array(log_out.v_read)[:rows] if measured else None,
        {},
    )
    plant = spec.plant
    plant.load_payload(float(log_out.payload_mass))
    fault = ""
    if isinstance(plant, HydraulicPlant):
        log.signals = {name: np.array(getattr(log_out.hydraulics, name))[:rows] for name in SIGNALS}
        plant.restore_state(from_kernel(log_out.hydraulic_state, HydraulicState))
    end = ServeEnd(int(output.end))
    period = spec.timing.every * spec.timing.dt
    if end is ServeEnd.FAULT:
        if int(log_out.status) == int(link_kernel().LEFT_LIMITS):
            error = log.divergence(rows - 1, rows, spec.limits, plant, period)
            fault = str(error) if error is not None else "the plant left its limits"
        else:
            f = log_out.failure
            fault = (
                f"the plant's step failed at t = {f.t:.6g} s (step {f.h:.3g} s, error norm {f.norm:.3g})"
            )
    steps = rows * spec.timing.every
    timing = spec.timing._replace(steps=steps, duration=steps * spec.timing.dt)
    result = assemble_result(replace(spec, timing=timing), log)
    result.controller = "remote"
    result = record_engine(result, "native", *kernel_build(), dynamics=dynamics)
    counts = {name: int(getattr(output, name)) for name in _COUNTS}
    result.metadata["plant_server"] = {"end": end.name, **counts, "fault": fault}
    link_counts = {name: int(getattr(output.link, name)) for name in output.link.fields}
    return PlantServerResult(
        result=result,
        end=end,
        max_lateness=float(output.max_lateness),
        link=link_counts,
        fault=fault,
        realtime=from_kernel(output.realtime, RealtimeGrants),
        **counts,
    )


_COUNTS = (
    "periods",
    "safe_periods",
    "safe_since",
    "watchdog_trips",
    "stale_commands",
    "missed_commands",
    "late_periods",
)
