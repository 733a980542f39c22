// The loop runner: a controller step driven by a plant's sensor frames at a fixed period, with the
// controller side's watchdog, the loop's timing statistics and its log. Twin of
// nnsmc_pin/realtime/loop_runner.py (the records and the Python call); the definitions are in
// src/cpp/loop.cpp.
//
// One period: (real time) sleep to the absolute deadline, then wait for the newest sensor frame
// (lockstep: wait for it); a frame whose sequence skips ahead is a gap (its frames lost); step the
// controller at the frame's t, send the command answering the frame's sequence, log the row. The
// watchdog latches the safe state (LoopSpec): from then on every period sends the SAFE command (the
// step's safe torque, flagged), and after spec.safe_periods of them STOP ends the run.
#pragma once

#include "nnsmc/api.hpp"

#include <atomic>
#include <memory>

#include "nnsmc/controllers/controller_step.hpp"
#include "nnsmc/realtime/latency.hpp"
#include "nnsmc/realtime/loop_log.hpp"
#include "nnsmc/realtime/loop_runner_spec.hpp"
#include "nnsmc/realtime/plant_link.hpp"
#include "nnsmc/realtime/realtime_session.hpp"

namespace nnsmc {

// What another thread reads and asks of a running loop (the Python call's progress and Ctrl-C).
struct LoopControl {
  std::atomic<long> periods{0};
  std::atomic<bool> stop{false};
};

class NNSMC_API LoopRunner {
 public:
  // std::invalid_argument for a bad spec (period, counts) or a step with more joints than a frame.
  LoopRunner(const LoopSpec& spec, ControllerStep& step, ControllerEnd& link);
  ~LoopRunner();
  LoopRunner(const LoopRunner&) = delete;
  LoopRunner& operator=(const LoopRunner&) = delete;

  // Run to the end (LoopEnd); `control` (optional) is read for stop and counts the periods. Once:
  // std::logic_error for a second run.
  LoopReport run(LoopControl* control = nullptr);

 private:
  // The newest frame into frame_ by deadline_ns: as soon as its sequence reaches `want` (on_time_),
  // else at the deadline the newest older one that came (not on time), else false.
  bool wait_frame(std::int64_t deadline_ns, std::uint64_t want);
  void period(long k, std::int64_t wake_ns, std::int64_t deadline_ns);
  void send(std::uint8_t flags, std::int32_t status);
  // The period's log row: filled after the command is sent, published after the update (with its
  // compute time).
  void begin_row(long k, std::int32_t status, std::uint8_t flags, double wake);
  void end_row(double compute);
  void latch(LoopEnd why, long k);

  LoopSpec spec_;
  ControllerStep& step_;
  ControllerEnd& link_;
  int n_;
  std::unique_ptr<LoopLog> log_;
  LatencyHistogram wake_, compute_, cycle_;
  SensorFrame frame_, scratch_;
  CommandFrame command_;
  Vector q_, v_, tau_;
  LoopReport report_;
  std::uint64_t last_sequence_ = 0;
  bool have_frame_ = false, fresh_ = false, on_time_ = false, safe_ = false, done_ = false, ran_ = false;
  long consecutive_missed_ = 0, consecutive_faults_ = 0, safe_sent_ = 0;
  std::int64_t arrival_ns_ = 0;
  double* row_ = nullptr;
};

}  // namespace nnsmc
