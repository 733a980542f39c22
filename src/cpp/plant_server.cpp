// The plant server (nnsmc/realtime/plant_server.hpp): the plant's half of the sampled loop
// (SampledPlant, nnsmc/simulation/sampled_plant.hpp) served over a plant link, in lockstep or in real time.
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>

#include "nnsmc/realtime/plant_server.hpp"
#include "nnsmc/realtime/realtime_session.hpp"
#include "nnsmc/simulation/sampled_plant.hpp"

namespace nnsmc {

namespace {

constexpr std::int64_t kWaitSlice = 50000000;  // [ns]: a wait looks at the cancel flag, and resends, this often

std::int64_t seconds_ns(double seconds) { return static_cast<std::int64_t>(seconds * 1e9); }

template <class Drive>
class Server {
 public:
  Server(const PlantServerSpec& spec, PlantEnd& link, BatchProgress* progress, Plant& arm, Drive& drive,
         int substeps, PlantServerOutput& result)
      : spec_(spec), run_(spec.run), link_(link), progress_(progress), drive_(drive), result_(result),
        n_(static_cast<int>(spec.run.q0.size())), q_(spec.run.q0), v_(spec.run.v0),
        plant_(spec.run, arm, drive, substeps, q_, v_), tau_cmd_(Vector::Zero(n_)), tau_brake_(Vector::Zero(n_)),
        p_a_(Vector::Zero(n_)), p_b_(Vector::Zero(n_)) {
    sensor_.n = static_cast<std::uint8_t>(n_);
  }

  void serve() {
    plant_.start();
    if (spec_.mode == ServeMode::LOCKSTEP)
      lockstep();
    else
      real_time();
  }

 private:
  static constexpr bool kHydraulic = std::is_same_v<Drive, HydraulicPlant>;

  bool cancelled() const { return progress_ && progress_->cancelled.load(std::memory_order_relaxed); }

  // Frame k of (q, v), flagged.
  void send(long k, const Vector& q, const Vector& v, std::uint8_t flags) noexcept {
    sensor_.sequence = static_cast<std::uint64_t>(k);
    sensor_.t = static_cast<double>(k) * run_.dt;
    for (int i = 0; i < n_; ++i) {
      sensor_.q[i] = q[i];
      sensor_.v[i] = v[i];
    }
    sensor_.flags = flags | (latched_ ? SENSOR_SAFE : 0);
    if constexpr (kHydraulic) {
      drive_.pressures(p_a_, p_b_);
      for (int i = 0; i < n_; ++i) {
        sensor_.p_a[i] = p_a_[i];
        sensor_.p_b[i] = p_b_[i];
      }
      sensor_.flags |= SENSOR_PRESSURES;
    }
    link_.write_sensor(sensor_);
  }

  void finish(ServeEnd end, std::uint8_t flags = 0) {
    result_.end = static_cast<int>(end);
    send(result_.periods, q_, v_, flags | SENSOR_END);
  }

  // The command answering frame k (the frame is sent again every kWaitSlice: a controller that
  // connects late, or a datagram lost), until `deadline_ns` (monotonic; 0: without bound). False at
  // the deadline or on a cancel (result_.end says which).
  bool await(long k, std::int64_t deadline_ns, bool resend) {
    for (;;) {
      if (cancelled()) {
        result_.end = static_cast<int>(ServeEnd::CANCELLED);
        return false;
      }
      std::int64_t wait = kWaitSlice;
      if (deadline_ns > 0) {
        const std::int64_t remaining = deadline_ns - monotonic_ns();
        if (remaining <= 0) {
          result_.end = static_cast<int>(ServeEnd::NO_COMMAND);
          return false;
        }
        wait = std::min(wait, remaining);
      }
      const LinkRead read = link_.read_command(command_, wait);
      if (read == LinkRead::FRAME) {
        // A STOP ends the run whichever frame it answers: a controller that stops may answer an older one.
        const bool answers = command_.sequence == static_cast<std::uint64_t>(k) || (command_.flags & COMMAND_STOP);
        if (answers && command_.n == n_) return true;
        ++result_.stale_commands;  // another period's answer, or another joint count
      } else if (read == LinkRead::TIMEOUT && resend) {
        send(k, plant_.q_read(), plant_.v_read(), 0);
      }
    }
  }

  // Hold the period's command: the safe state if asked for or latched, else the command.
  void hold() {
    const bool safe = latched_ || (held_.flags & COMMAND_SAFE);
    for (int i = 0; i < n_; ++i) tau_cmd_[i] = held_.tau[i];
    if (!safe) {
      plant_.hold(tau_cmd_);
      return;
    }
    ++result_.safe_periods;
    if (latched_) {  // the controller is gone: the plant's own safe torque (the brake on its true velocity)
      for (int i = 0; i < n_; ++i) tau_brake_[i] = spec_.brake.size() ? -spec_.brake[i] * v_[i] : 0.0;
      plant_.hold_safe(tau_brake_);
    } else {
      plant_.hold_safe(tau_cmd_);  // the controller's own safe torque, for torque sources
    }
  }

  // Hold, record and advance period k; false where the plant failed (the run then ends).
  bool period(long k) {
    hold();
    const Vector& logged = latched_ ? tau_brake_ : tau_cmd_;
    if (k % run_.every == 0 && !plant_.record(result_.log, k, logged)) return false;
    if (!plant_.advance(result_.log, k)) return false;
    ++result_.periods;
    if (progress_) progress_->periods.store(result_.periods, std::memory_order_relaxed);
    return true;
  }

  void lockstep() {
    const std::int64_t timeout = seconds_ns(spec_.command_timeout);
    for (long k = 0; k < run_.steps; ++k) {
      plant_.measure(k);
      send(k, plant_.q_read(), plant_.v_read(), 0);
      if (!await(k, timeout > 0 ? monotonic_ns() + timeout : 0, true)) return finish(static_cast<ServeEnd>(result_.end));
      if (command_.flags & COMMAND_STOP) return finish(ServeEnd::STOPPED);
      held_ = command_;
      if (!period(k)) return finish(ServeEnd::FAULT, SENSOR_FAULT);
    }
    finish(ServeEnd::FINISHED);
  }

  // Frame k at k's deadline; its answer awaited until half a period later (meanwhile a late answer to
  // an earlier frame, newer than the one held, is held); then hold, advance, and sleep to the next
  // deadline. The first answer is awaited without the clock (command_timeout).
  void real_time() {
    RealtimeSession session(spec_.realtime);
    result_.realtime = session.grants();
    const std::int64_t period_ns = seconds_ns(run_.dt);
    const std::int64_t timeout = seconds_ns(spec_.command_timeout);
    plant_.measure(0);
    send(0, plant_.q_read(), plant_.v_read(), 0);
    if (!await(0, timeout > 0 ? monotonic_ns() + timeout : 0, true)) return finish(static_cast<ServeEnd>(result_.end));
    held_ = command_;
    std::int64_t deadline = monotonic_ns();
    long silent = 0;  // periods without a new command
    for (long k = 0; k < run_.steps; ++k) {
      if (cancelled()) return finish(ServeEnd::CANCELLED);
      if (k > 0) {
        plant_.measure(k);
        send(k, plant_.q_read(), plant_.v_read(), 0);
        const std::int64_t until = deadline + period_ns / 2;
        bool fresh = false, newer = false;  // k's answer; a newer one than held (a late answer)
        for (std::int64_t remaining = until - monotonic_ns(); remaining > 0; remaining = until - monotonic_ns()) {
          if (link_.read_command(command_, remaining) != LinkRead::FRAME || command_.n != n_) continue;
          if (command_.sequence == static_cast<std::uint64_t>(k) || (command_.flags & COMMAND_STOP)) {
            fresh = true;
            break;
          }
          if (command_.sequence > held_.sequence && command_.sequence < static_cast<std::uint64_t>(k)) {
            held_ = command_;  // the newest received, until k's comes
            newer = true;
          } else {
            ++result_.stale_commands;  // the sequence did not advance: the controller's clock stands
          }
        }
        if (fresh) held_ = command_;
        if (!fresh) ++result_.missed_commands;
        if (fresh || newer) {
          silent = 0;
        } else if (++silent > spec_.watchdog_periods && !latched_) {
          latched_ = true;
          result_.safe_since = k;
          result_.watchdog_trips = 1;
        }
      }
      if (held_.flags & COMMAND_STOP) return finish(ServeEnd::STOPPED);
      if (!period(k)) return finish(ServeEnd::FAULT, SENSOR_FAULT);
      deadline += period_ns;
      if (monotonic_ns() > deadline) ++result_.late_periods;  // the period's work overran its deadline
      const timespec wake{static_cast<time_t>(deadline / 1000000000), static_cast<long>(deadline % 1000000000)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr) == EINTR) {
      }
      result_.max_lateness = std::max(result_.max_lateness, 1e-9 * static_cast<double>(monotonic_ns() - deadline));
    }
    finish(ServeEnd::FINISHED);
  }

  const PlantServerSpec& spec_;
  const RunSpec& run_;
  PlantEnd& link_;
  BatchProgress* progress_;
  Drive& drive_;
  PlantServerOutput& result_;
  int n_;
  Vector q_, v_;
  SampledPlant<Drive> plant_;
  Vector tau_cmd_, tau_brake_, p_a_, p_b_;
  SensorFrame sensor_;
  CommandFrame command_, held_;
  bool latched_ = false;
};

}  // namespace

PlantServerOutput serve_plant(const PlantServerSpec& spec, PlantEnd& link, BatchProgress* progress) {
  const RunSpec& run = spec.run;
  const auto n = static_cast<int>(run.q0.size());
  if (n < 1 || n > kMaxLinkJoints)
    throw std::invalid_argument("the plant has " + std::to_string(n) + " joints; a frame holds 1 to " +
                                std::to_string(kMaxLinkJoints));
  if (spec.brake.size() != 0 && spec.brake.size() != n)
    throw std::invalid_argument("PlantServerSpec.brake has " + std::to_string(spec.brake.size()) +
                                " entries, expected 0 (no brake) or " + std::to_string(n));
  if (std::holds_alternative<ContinuousDrive>(run.drive))
    throw std::invalid_argument("the plant server serves a sampled run (mode='sampled'), not a continuous one");
  if (!(run.dt > 0.0) || run.steps < 1 || run.every < 1)
    throw std::invalid_argument("the run's dt, steps and every must be positive");
  PlantServerOutput result;
  const long rows = (run.steps + run.every - 1) / run.every;
  result.log = sized_output(run, rows, 0);
  Plant arm(run.plant);
  if (const auto* bench = std::get_if<HydraulicDrive>(&run.drive)) {
    HydraulicPlant drive(bench->bench, arm, n);
    Server<HydraulicPlant>(spec, link, progress, arm, drive, bench->substeps, result).serve();
    result.log.hydraulic_state = drive.final_state();
  } else {
    TorqueSources drive(arm, run.plant.actuators, n);
    Server<TorqueSources>(spec, link, progress, arm, drive, std::get<SampledTorqueDrive>(run.drive).substeps,
                          result)
        .serve();
  }
  result.log.payload_mass = arm.mass();
  result.link = link.counters();
  return result;
}

}  // namespace nnsmc
