// The loop runner's records, with their field lists: declarations only. The implementation is
// nnsmc/realtime/loop_runner.hpp; the Python twin (the records and the call) nnsmc_pin/realtime/loop_runner.py.
#pragma once

#include <string>

#include "nnsmc/controllers/controller_step_spec.hpp"
#include "nnsmc/realtime/latency_spec.hpp"
#include "nnsmc/realtime/loop_log_spec.hpp"
#include "nnsmc/realtime/plant_link_spec.hpp"
#include "nnsmc/realtime/realtime_session_spec.hpp"

namespace nnsmc {

struct LoopSpec {
  double period = 1e-3;  // the control period [s]
  long periods = 0;      // periods to run; 0: until the plant ends its run or the loop is stopped
  // Lockstep: each period waits for the plant's frame (up to frame_timeout) and no clock runs, so a
  // run is deterministic. Otherwise the loop wakes on its own grid of absolute deadlines
  // (clock_nanosleep, CLOCK_MONOTONIC), phased by the first frame to wake a quarter period before
  // each frame is due, and waits for the frame at most half a period.
  bool lockstep = false;
  double frame_timeout = 1.0;  // lockstep: the wait after which a period has missed its frame [s]
  double first_frame_timeout = 10.0;  // both modes: the wait for the first frame (the plant starting) [s]
  // The watchdog: the loop goes safe (latched: the SAFE command for safe_periods, then STOP) after
  // missed_frames consecutive periods without a new frame, faults_to_safe consecutive faulted steps
  // (a NaN frame is one), or a gap of more than max_sequence_gap frames in the sensor sequence.
  long missed_frames = 20;
  long faults_to_safe = 1;
  long max_sequence_gap = 20;
  long safe_periods = 20;
  RealtimeRequest realtime;     // SCHED_FIFO, mlockall, CPU affinity for the loop's thread
  std::string log;              // the loop's log file (loop_log_spec.hpp); empty: none
  long log_capacity = 1 << 14;  // rows in the log's ring
};
NNSMC_FIELDS(LoopSpec, period, periods, lockstep, frame_timeout, first_frame_timeout, missed_frames, faults_to_safe,
             max_sequence_gap, safe_periods, realtime, log, log_capacity)

// Why a loop ended. The SAFE_ ends latched the safe state first.
enum class LoopEnd : int {
  PERIODS = 0,            // spec.periods done (STOP sent)
  PLANT_ENDED = 1,        // a frame flagged SENSOR_END
  STOPPED = 2,            // stop requested (Ctrl-C, SIGTERM; STOP sent)
  NO_FIRST_FRAME = 3,     // no frame within first_frame_timeout
  SAFE_MISSED_FRAMES = 4,
  SAFE_FAULT = 5,
  SAFE_SEQUENCE_GAP = 6,
  SAFE_PLANT = 7,         // the plant flagged its own safe state or a fault
};

struct LoopReport {
  int end = 0;             // LoopEnd
  long periods = 0;        // periods run
  long frames = 0;         // sensor frames the step took
  long late_frames = 0;    // periods whose frame did not come within its wait (lockstep: frame_timeout)
  long lost_frames = 0;    // frames skipped in the sensor sequence (the sum of its gaps)
  long sequence_gaps = 0;  // gaps in the sensor sequence
  long nan_frames = 0;     // frames whose q or v was not finite
  long faulted_steps = 0;  // steps that returned a fault (NaN frames included)
  long deadline_misses = 0;  // periods whose work ended after the next deadline (real time)
  long safe_commands = 0;    // SAFE commands sent
  long first_safe_period = -1;  // the period where the loop latched safe (-1: never)
  long fault_period = -1;  // the period of the first fault, of the first of the missed frames, or of the gap
  LatencySummary wake;     // wake-up latency: the wake after each deadline (real time) [s]
  LatencySummary compute;  // the controller step's compute time [s]
  LatencySummary cycle;    // the frame's arrival to the command's send [s]
  StepCounters step;
  LinkCounters link;
  LoopLogStats log;
  RealtimeGrants realtime;
};
NNSMC_FIELDS(LoopReport, end, periods, frames, late_frames, lost_frames, sequence_gaps, nan_frames, faulted_steps,
             deadline_misses, safe_commands, first_safe_period, fault_period, wake, compute, cycle, step, link, log,
             realtime)

}  // namespace nnsmc
