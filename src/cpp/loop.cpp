// The loop runner's translation unit (realtime/loop_runner.hpp); the loop's log is loop_log.cpp's, its
// real-time session realtime_session.cpp's.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <sys/mman.h>
#include <unistd.h>

#include <time.h>

#include "nnsmc/realtime/loop_log.hpp"
#include "nnsmc/realtime/loop_runner.hpp"

namespace nnsmc {

namespace {

std::int64_t now_ns() noexcept {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

void sleep_until(std::int64_t deadline_ns) noexcept {
  timespec ts{static_cast<time_t>(deadline_ns / 1000000000LL), static_cast<long>(deadline_ns % 1000000000LL)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::int64_t to_ns(double seconds) { return static_cast<std::int64_t>(std::llround(seconds * 1e9)); }

bool finite(const Vector& x) noexcept {
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i])) return false;
  return true;
}


}  // namespace

LoopRunner::LoopRunner(const LoopSpec& spec, ControllerStep& step, ControllerEnd& link)
    : spec_(spec), step_(step), link_(link), n_(step.nv()), q_(n_), v_(n_), tau_(Vector::Zero(n_)) {
  auto positive = [](const char* name, double value) {
    if (!(value > 0.0 && std::isfinite(value)))
      throw std::invalid_argument(std::string("LoopSpec.") + name + " must be finite and > 0, got " +
                                  std::to_string(value));
  };
  positive("period", spec.period);
  positive("frame_timeout", spec.frame_timeout);
  positive("first_frame_timeout", spec.first_frame_timeout);
  for (const auto& [name, seconds] : {std::pair<const char*, double>{"period", spec.period},
                                      {"frame_timeout", spec.frame_timeout},
                                      {"first_frame_timeout", spec.first_frame_timeout}})
    if (seconds > 1e6)
      throw std::invalid_argument(std::string("LoopSpec.") + name + " is " + std::to_string(seconds) +
                                  " s; give at most 1e6 s (about 11 days)");
  auto count = [](const char* name, long value, long least) {
    if (value < least)
      throw std::invalid_argument(std::string("LoopSpec.") + name + " must be >= " + std::to_string(least) +
                                  ", got " + std::to_string(value));
  };
  count("periods", spec.periods, 0);
  count("missed_frames", spec.missed_frames, 1);
  count("faults_to_safe", spec.faults_to_safe, 1);
  count("max_sequence_gap", spec.max_sequence_gap, 0);
  count("safe_periods", spec.safe_periods, 1);
  count("log_capacity", spec.log_capacity, 1);
  if (spec.log_capacity > (1L << 24))
    throw std::invalid_argument("LoopSpec.log_capacity " + std::to_string(spec.log_capacity) +
                                " rows is more than 2^24 (16.8 million): a ring of a few seconds is enough");
  if (std::abs(spec.period - step.spec().dt) > 1e-12 * step.spec().dt)
    throw std::invalid_argument("LoopSpec.period " + std::to_string(spec.period) +
                                " s differs from the controller step's dt " + std::to_string(step.spec().dt) +
                                " s: run the loop at the period the law was built for");
  if (n_ > kMaxLinkJoints)
    throw std::invalid_argument("the controller has " + std::to_string(n_) + " joints; a frame carries at most " +
                                std::to_string(kMaxLinkJoints));
  if (!spec.log.empty())
    log_ = std::make_unique<LoopLog>(spec.log, static_cast<std::uint32_t>(n_),
                                     static_cast<std::uint32_t>(step.gain_width()), spec.period,
                                     static_cast<std::uint64_t>(spec.log_capacity));
  command_.n = static_cast<std::uint8_t>(n_);
}

LoopRunner::~LoopRunner() = default;

bool LoopRunner::wait_frame(std::int64_t deadline_ns, std::uint64_t want) {
  bool older = false;  // a frame newer than the last one taken, but older than `want`
  for (;;) {
    const std::int64_t remaining = std::max<std::int64_t>(deadline_ns - now_ns(), 0);
    const LinkRead read = link_.read_sensor(scratch_, remaining);  // 0 polls (the window has closed)
    if (read == LinkRead::TIMEOUT) {
      on_time_ = false;
      return older;  // the window closed: an older frame is taken late, else none came
    }
    if (read == LinkRead::REFUSED) continue;  // counted by the link
    if (have_frame_ && scratch_.sequence <= last_sequence_) continue;  // a stale or repeated frame
    if (!older || scratch_.sequence > frame_.sequence) frame_ = scratch_;
    arrival_ns_ = now_ns();
    while (link_.read_sensor(scratch_, 0) == LinkRead::FRAME)  // the newest wins; the skipped are a gap
      if (scratch_.sequence > frame_.sequence) frame_ = scratch_;
    if (frame_.sequence >= want || !have_frame_) {
      on_time_ = true;
      return true;
    }
    older = true;  // the previous period's frame, come late: wait on for this period's
  }
}

void LoopRunner::send(std::uint8_t flags, std::int32_t status) {
  command_.flags = flags;
  command_.sequence = frame_.sequence;
  command_.status = status;
  for (int i = 0; i < n_; ++i) command_.tau[static_cast<size_t>(i)] = tau_[i];
  link_.write_command(command_);
  if (flags & COMMAND_SAFE) ++report_.safe_commands;
}

void LoopRunner::latch(LoopEnd why, long k) {
  if (safe_) return;
  safe_ = true;
  report_.end = static_cast<int>(why);
  report_.first_safe_period = k;
  step_.send_safe(tau_);
}

void LoopRunner::begin_row(long k, std::int32_t status, std::uint8_t flags, double wake) {
  row_ = log_ ? log_->row() : nullptr;
  if (row_ == nullptr) return;
  row_[0] = static_cast<double>(k);
  row_[1] = static_cast<double>(frame_.sequence);
  row_[2] = frame_.t;
  row_[3] = status;
  row_[4] = flags;
  row_[5] = wake;
  row_[6] = 0.0;
  double* p = row_ + kLoopLogScalars;
  const ReferenceSample& ref = step_.reference();
  const Vector* blocks[] = {&q_, &v_, &ref.q, &ref.v, &step_.law_torque(), &tau_};
  for (const Vector* x : blocks) {
    Eigen::Map<Vector>(p, n_) = *x;
    p += n_;
  }
  step_.log_gains(p);  // before the update: the gains that made this command, as the simulator logs
}

void LoopRunner::end_row(double compute) {
  if (row_ == nullptr) return;  // no log, or a full ring (the row was counted as dropped)
  row_[6] = compute;
  log_->publish();
}

void LoopRunner::period(long k, std::int64_t wake_ns, std::int64_t deadline_ns) {
  std::int32_t status = -1;  // no frame this period
  const double wake = deadline_ns > 0 ? static_cast<double>(wake_ns - deadline_ns) * 1e-9 : 0.0;
  if (fresh_) {
    if (frame_.flags & SENSOR_END) {
      if (!safe_) report_.end = static_cast<int>(LoopEnd::PLANT_ENDED);
      done_ = true;
      return;
    }
    if (have_frame_ && frame_.sequence > last_sequence_ + 1) {
      const std::uint64_t gap = frame_.sequence - last_sequence_ - 1;  // > 0, in the frames' own type
      const std::uint64_t limit = static_cast<std::uint64_t>(spec_.max_sequence_gap);
      report_.lost_frames += static_cast<long>(std::min<std::uint64_t>(gap, 1u << 30));
      ++report_.sequence_gaps;
      if (gap > limit) {
        if (report_.fault_period < 0) report_.fault_period = k;
        latch(LoopEnd::SAFE_SEQUENCE_GAP, k);
      }
    }
    if (!on_time_) ++report_.late_frames;  // the previous period's frame, taken at the window's close
    have_frame_ = true;
    last_sequence_ = frame_.sequence;
    ++report_.frames;
    consecutive_missed_ = 0;
    // A frame of another joint count reads as not finite on the joints it lacks: the step's guard
    // makes it a fault (NON_FINITE_STATE), never a zero silently taken for a measurement.
    const double missing = std::numeric_limits<double>::quiet_NaN();
    for (int i = 0; i < n_; ++i) {
      const bool has = i < frame_.n && frame_.n == n_;
      q_[i] = has ? frame_.q[static_cast<size_t>(i)] : missing;
      v_[i] = has ? frame_.v[static_cast<size_t>(i)] : missing;
    }
    if (!finite(q_) || !finite(v_)) ++report_.nan_frames;
    if ((frame_.flags & (SENSOR_SAFE | SENSOR_FAULT)) && !safe_) {
      if (report_.fault_period < 0) report_.fault_period = k;
      latch(LoopEnd::SAFE_PLANT, k);
    }
    bool adapt = false;
    std::int64_t start = now_ns();
    if (!safe_) {
      const StepStatus s = step_.command(frame_.t, q_, v_, tau_);
      status = static_cast<std::int32_t>(s);
      if (faulted(s)) {
        ++report_.faulted_steps;
        if (report_.fault_period < 0) report_.fault_period = k;
        if (++consecutive_faults_ >= spec_.faults_to_safe) latch(LoopEnd::SAFE_FAULT, k);
      } else {
        consecutive_faults_ = 0;
        adapt = true;
      }
    }
    std::int64_t spent = now_ns() - start;
    // The command goes out before the update: the update changes the next period's law only.
    send(safe_ ? COMMAND_SAFE : 0, status < 0 ? static_cast<std::int32_t>(StepStatus::OK) : status);
    cycle_.add(now_ns() - arrival_ns_);
    begin_row(k, status, safe_ ? COMMAND_SAFE : 0, wake);
    if (adapt) {
      start = now_ns();
      step_.adapt();
      spent += now_ns() - start;
    }
    compute_.add(spent);
    end_row(static_cast<double>(spent) * 1e-9);
  } else {
    ++report_.late_frames;
    if (++consecutive_missed_ >= spec_.missed_frames && !safe_) {
      if (report_.fault_period < 0) report_.fault_period = k - spec_.missed_frames + 1;  // the first missed
      latch(LoopEnd::SAFE_MISSED_FRAMES, k);
    }
    if (safe_ && have_frame_) send(COMMAND_SAFE, status);
    begin_row(k, status, safe_ ? COMMAND_SAFE : 0, wake);
    end_row(0.0);
  }
  if (safe_ && ++safe_sent_ >= spec_.safe_periods) {
    send(COMMAND_SAFE | COMMAND_STOP, status);
    done_ = true;
  }
}

LoopReport LoopRunner::run(LoopControl* control) {
  if (ran_) throw std::logic_error("a LoopRunner runs once (its log is closed): build another for the next run");
  ran_ = true;
  RealtimeSession session(spec_.realtime);
  report_ = LoopReport{};
  report_.realtime = session.grants();
  const std::int64_t period_ns = to_ns(spec_.period);
  // The first frame, in slices of 50 ms that hear a stop.
  const std::int64_t first_deadline = now_ns() + to_ns(spec_.first_frame_timeout);
  fresh_ = false;
  bool stopped = false;
  while (!fresh_ && !stopped && now_ns() < first_deadline) {
    fresh_ = wait_frame(std::min(first_deadline, now_ns() + 50000000), 0);
    stopped = control != nullptr && control->stop.load(std::memory_order_relaxed);
  }
  if (!fresh_) {
    report_.end = static_cast<int>(stopped ? LoopEnd::STOPPED : LoopEnd::NO_FIRST_FRAME);
  } else {
    // The first frame is period 0. In real time the loop then wakes a quarter period before each
    // frame is due and waits for it until half a period after; the frame's arrival moves the time it
    // is due by a quarter of its error (at most an eighth of a period a period), so the loop stays in
    // phase with a plant that keeps its own clock.
    std::int64_t due = arrival_ns_ + period_ns;
    std::uint64_t want = frame_.sequence + 1;  // the frame due next period, on the plant's count
    for (long k = 0;; ++k) {
      if (k == 0) {
        period(0, 0, 0);
      } else if (spec_.lockstep) {
        fresh_ = wait_frame(now_ns() + to_ns(spec_.frame_timeout), last_sequence_ + 1);
        period(k, 0, 0);
      } else {
        const std::int64_t wake_at = due - period_ns / 4;
        sleep_until(wake_at);
        const std::int64_t wake = now_ns();
        wake_.add(wake - wake_at);
        fresh_ = wait_frame(due + period_ns / 2, want);
        const bool in_window = fresh_ && on_time_ && arrival_ns_ > wake + 2000;
        period(k, wake, wake_at);
        std::int64_t error = 0;
        if (in_window) error = arrival_ns_ - due;
        else if (fresh_ && on_time_) error = -period_ns / 4;  // it was there before the loop woke: early
        else error = period_ns / 2;  // it came after the wait, or not at all: the loop wakes too early
        due += period_ns + std::clamp<std::int64_t>(error / 4, -period_ns / 8, period_ns / 8);
        want = std::max(want, fresh_ ? frame_.sequence : 0) + 1;
        const std::int64_t now = now_ns();
        if (now > due - period_ns / 4) {
          ++report_.deadline_misses;  // the period's work ended after the next wake-up
          while (due - period_ns / 4 < now) {  // the missed wake-ups are skipped, not chased
            due += period_ns;
            ++want;
          }
        }
      }
      report_.periods = k + 1;
      if (control != nullptr) control->periods.store(k + 1, std::memory_order_relaxed);
      if (done_) break;
      const bool stop = control != nullptr && control->stop.load(std::memory_order_relaxed);
      if (stop || (spec_.periods > 0 && k + 1 >= spec_.periods)) {
        if (!safe_) report_.end = static_cast<int>(stop ? LoopEnd::STOPPED : LoopEnd::PERIODS);
        send(COMMAND_STOP | (safe_ ? COMMAND_SAFE : 0), static_cast<std::int32_t>(step_.status()));
        break;
      }
    }
  }
  if (log_) {
    log_->close();
    report_.log = log_->stats();
  }
  report_.wake = wake_.summary();
  report_.compute = compute_.summary();
  report_.cycle = cycle_.summary();
  report_.step = step_.counters();
  report_.link = link_.counters();
  return report_;
}

}  // namespace nnsmc
