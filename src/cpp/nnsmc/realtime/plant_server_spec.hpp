// The plant server's records: what it serves (a run's plant half, the mode, the watchdog, the safe
// torque of torque sources) and what it returns (the plant's log and counts), with their field lists:
// declarations only. The implementation is nnsmc/realtime/plant_server.hpp.
#pragma once

#include <cstdint>

#include "nnsmc/realtime/plant_link_spec.hpp"
#include "nnsmc/realtime/realtime_session_spec.hpp"
#include "nnsmc/simulation/simulator_spec.hpp"

namespace nnsmc {

// How the plant keeps time: in lockstep it waits for the command answering each sensor frame (a
// deterministic run, equal to the simulator's sampled mode); in real time it advances at a fixed
// period on absolute deadlines and holds the newest command it has.
enum class ServeMode : int { LOCKSTEP = 0, REAL_TIME = 1 };

struct PlantServerSpec {
  RunSpec run;  // the run as the simulator gets it (run_record.kernel_run); its plant half is served
  ServeMode mode = ServeMode::LOCKSTEP;
  // Real time: more periods than this without a new command (none arrived, or its sequence did not
  // advance past the held one's) put the plant in its safe state, latched to the run's end.
  long watchdog_periods = 20;
  // The safe torque of torque sources, a damping brake tau = -brake v [N m s/rad] per joint, clipped to
  // the actuator limits: what a servo drive's dynamic braking gives when its controller is gone. The
  // hydraulic plant's safe state is its own (spools centred).
  Vector brake;
  // How long the plant waits for a command before it ends the run (lockstep: for each command; real
  // time: for the first one, after which the watchdog takes over) [s]; 0: without bound.
  double command_timeout = 0.0;
  RealtimeRequest realtime;  // real time: SCHED_FIFO, mlockall, CPU affinity for the serving thread
};
NNSMC_FIELDS(PlantServerSpec, run, mode, watchdog_periods, brake, command_timeout, realtime)

// Why a served run ended.
enum class ServeEnd : int {
  FINISHED = 0,   // all the run's periods
  STOPPED = 1,    // a command flagged STOP
  NO_COMMAND = 2, // no command within command_timeout
  FAULT = 3,      // the plant failed (log.status says how: LEFT_LIMITS or STEP_FAILED)
  CANCELLED = 4,  // cancelled from outside (Ctrl-C, SIGTERM)
};

struct PlantServerOutput {
  RunOutput log;       // the plant's log (true q, v, applied tau, the command held, the hydraulic signals)
  int end = 0;         // a ServeEnd
  long periods = 0;    // control periods served (advanced)
  long safe_periods = 0;      // periods held in the safe state (asked by the controller or latched)
  long safe_since = -1;       // the period the watchdog latched the safe state at, or -1
  long watchdog_trips = 0;    // 0 or 1: the watchdog latches once
  long stale_commands = 0;    // commands skipped: lockstep, another period's; real time, not newer than held
  long missed_commands = 0;   // real time: periods whose own answer did not come in time
  long late_periods = 0;      // real time: periods that started after their deadline
  double max_lateness = 0.0;  // real time: the largest wake-up after a deadline [s]
  LinkCounters link;          // the plant end's counts
  RealtimeGrants realtime;    // real time: what the operating system granted
};
NNSMC_FIELDS(PlantServerOutput, log, end, periods, safe_periods, safe_since, watchdog_trips, stale_commands,
             missed_commands, late_periods, max_lateness, link, realtime)

}  // namespace nnsmc
