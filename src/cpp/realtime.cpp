// The real-time family's translation unit: the controller step (nnsmc/realtime/controller_step.hpp),
// twin of nnsmc_pin/realtime/controller_step.py, then the plant link's transports
// (nnsmc/realtime/plant_link.hpp) and the plant server (nnsmc/realtime/plant_server.hpp). Everything
// after a constructor is noexcept and allocates nothing: the vectors are sized there, and every
// assignment below is between vectors of their size (Eigen resizes, and so allocates, only on a size
// change).
#include <fcntl.h>
#include <linux/futex.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <thread>

#include "nnsmc/controllers/controller.hpp"
#include "nnsmc/model/dynamics.hpp"
#include "nnsmc/plant/actuators.hpp"
#include "nnsmc/realtime/controller_step.hpp"
#include "nnsmc/realtime/plant_link.hpp"
#include "nnsmc/realtime/plant_server.hpp"
#include "nnsmc/simulation/run_checks.hpp"
#include "nnsmc/simulation/simulator.hpp"

namespace nnsmc {

namespace {

constexpr double kGridTolerance = 1e-6;  // |gap - m| in periods: a step on the period grid

std::string number(double x) { return std::to_string(x); }

// A guard vector: empty, or one finite-or-infinite number per joint.
void check_guard(const Vector& x, Eigen::Index n, const char* name) {
  if (x.size() != 0 && x.size() != n)
    throw std::invalid_argument(std::string("ControllerStepSpec.") + name + " has " + std::to_string(x.size()) +
                                " entries, expected 0 (no bound) or " + std::to_string(n));
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (std::isnan(x[i]))
      throw std::invalid_argument(std::string("ControllerStepSpec.") + name + " has NaN at joint " +
                                  std::to_string(i) + ": give a number or inf for no bound");
}

const ControllerStepSpec& checked(const ControllerStepSpec& spec) {
  if (!spec.controller.nominal) throw std::invalid_argument("ControllerStepSpec.controller has no nominal model");
  const Eigen::Index n = spec.controller.nominal->nv();
  if (reference_dof(spec.reference) != n)
    throw std::invalid_argument("ControllerStepSpec.reference drives " + std::to_string(reference_dof(spec.reference)) +
                                " joints, the nominal model has " + std::to_string(n));
  check_reference(spec.reference, n);
  check_controller(spec.controller, n);
  if (!(spec.dt > 0.0) || !std::isfinite(spec.dt))
    throw std::invalid_argument("ControllerStepSpec.dt is " + number(spec.dt) + ", expected a period > 0 [s]");
  const ActuatorSpec& limits = spec.limits;
  if (limits.torque.size() != n || (limits.rate.size() && limits.rate.size() != n))
    throw std::invalid_argument("ControllerStepSpec.limits: one torque limit per joint (inf for none) and no rate "
                                "limit or one per joint");
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(limits.torque[i] > 0.0) || (limits.rate.size() && !(limits.rate[i] > 0.0)))
      throw std::invalid_argument("ControllerStepSpec.limits at joint " + std::to_string(i) +
                                  ": the torque and rate limits must be > 0 (inf for none)");
  check_guard(spec.position_min, n, "position_min");
  check_guard(spec.position_max, n, "position_max");
  check_guard(spec.velocity_limit, n, "velocity_limit");
  if (spec.position_min.size() && spec.position_max.size())
    for (Eigen::Index i = 0; i < n; ++i)
      if (!(spec.position_min[i] < spec.position_max[i]))
        throw std::invalid_argument("ControllerStepSpec.position_min >= position_max at joint " + std::to_string(i));
  for (Eigen::Index i = 0; i < spec.velocity_limit.size(); ++i)
    if (!(spec.velocity_limit[i] > 0.0))
      throw std::invalid_argument("ControllerStepSpec.velocity_limit at joint " + std::to_string(i) +
                                  " must be > 0 (inf for none)");
  if (spec.max_missed < 0)
    throw std::invalid_argument("ControllerStepSpec.max_missed is " + std::to_string(spec.max_missed) +
                                ", expected >= 0 periods");
  if (spec.safe != SafeCommand::GRAVITY_HOLD && spec.safe != SafeCommand::ZERO)
    throw std::invalid_argument("ControllerStepSpec.safe is not a SafeCommand");
  const bool generated = spec.dynamics == RigidBodyTerms::GENERATED;
  if ((spec.controller.nominal->generated != nullptr) != generated)
    throw std::invalid_argument(std::string("ControllerStepSpec.dynamics is ") + (generated ? "generated" : "pinocchio") +
                                ", but the nominal model evaluates by the other dynamics");
  return spec;
}

bool finite(const Vector& x) noexcept {
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i])) return false;
  return true;
}

}  // namespace

ControllerStep::ControllerStep(const ControllerStepSpec& spec)
    : spec_(checked(spec)),
      n_(spec_.controller.nominal->nv()),
      controller_(spec_.controller),
      nominal_(std::make_unique<Dynamics>(*spec_.controller.nominal)),
      q_(Vector::Zero(n_)), v_(Vector::Zero(n_)),
      tau_law_(Vector::Constant(n_, std::numeric_limits<double>::quiet_NaN())),
      tau_sent_(Vector::Zero(n_)), q_good_(Vector::Zero(n_)), ref_(n_) {
  ref_.q.setZero();
  ref_.v.setZero();
  ref_.a.setZero();
}

ControllerStep::~ControllerStep() = default;

StepStatus ControllerStep::step(double t, Eigen::Ref<const Vector> q, Eigen::Ref<const Vector> v,
                                Eigen::Ref<Vector> tau) noexcept {
  const StepStatus status = command(t, q, v, tau);
  adapt();
  return status;
}

// The period grid: the first step starts the clock; after it, t - t_good must be m >= 1 periods
// (within kGridTolerance), with m - 1 <= max_missed missed ones. Anything else latches TIME_JUMP.
bool ControllerStep::clock_ok(double t) noexcept {
  if (latched_) return false;
  if (!std::isfinite(t)) {
    latched_ = true;
    return false;
  }
  if (!started_) {
    gap_ = 1;
    return true;
  }
  const double gap = (t - t_good_) / spec_.dt;
  const double m = std::nearbyint(gap);
  if (!(std::abs(gap - m) <= kGridTolerance) || !(m >= 1.0) || m - 1.0 > static_cast<double>(spec_.max_missed)) {
    latched_ = true;
    return false;
  }
  gap_ = static_cast<long>(m);
  return true;
}

StepStatus ControllerStep::guard() const noexcept {
  if (!finite(q_) || !finite(v_)) return StepStatus::NON_FINITE_STATE;
  for (Eigen::Index i = 0; i < spec_.position_min.size(); ++i)
    if (q_[i] < spec_.position_min[i]) return StepStatus::OUT_OF_RANGE;
  for (Eigen::Index i = 0; i < spec_.position_max.size(); ++i)
    if (q_[i] > spec_.position_max[i]) return StepStatus::OUT_OF_RANGE;
  for (Eigen::Index i = 0; i < spec_.velocity_limit.size(); ++i)
    if (std::abs(v_[i]) > spec_.velocity_limit[i]) return StepStatus::OUT_OF_RANGE;
  if (!finite(ref_.q) || !finite(ref_.v) || !finite(ref_.a)) return StepStatus::NON_FINITE_REFERENCE;
  return StepStatus::OK;
}

// The safe command, through the torque limit only (a fault must not be slowed by the rate limit).
void ControllerStep::send_safe(Eigen::Ref<Vector> tau) noexcept {
  if (spec_.safe == SafeCommand::GRAVITY_HOLD && have_good_) {
    const Vector& gravity = nominal_->gravity(q_good_);
    for (Eigen::Index i = 0; i < n_; ++i)
      tau_sent_[i] = std::min(std::max(gravity[i], -spec_.limits.torque[i]), spec_.limits.torque[i]);
  } else {
    tau_sent_.setZero();
  }
  if (tau.size() == n_) tau = tau_sent_;
}

StepStatus ControllerStep::command(double t, Eigen::Ref<const Vector> q, Eigen::Ref<const Vector> v,
                                   Eigen::Ref<Vector> tau) noexcept {
  ++counters_.steps;
  pending_ = false;
  StepStatus status = StepStatus::OK;
  if (q.size() != n_ || v.size() != n_ || tau.size() != n_) {
    status = StepStatus::NON_FINITE_STATE;  // a frame of the wrong size is no state
    tau_law_.setConstant(std::numeric_limits<double>::quiet_NaN());
  } else if (!clock_ok(t)) {
    status = StepStatus::TIME_JUMP;
    tau_law_.setConstant(std::numeric_limits<double>::quiet_NaN());
  } else {
    t_ = t;
    q_ = q;
    v_ = v;
    sample_reference(spec_.reference, t, ref_);
    status = guard();
    // The law's torque is computed on a faulted state too (torque() changes nothing), so that
    // law_torque() is what the law would have commanded, as the simulator's log records it.
    controller_->torque(t, q_, v_, ref_, tau_law_);
    if (status == StepStatus::OK && !finite(tau_law_)) status = StepStatus::NON_FINITE_TORQUE;
  }
  if (faulted(status)) {
    switch (status) {
      case StepStatus::NON_FINITE_STATE: ++counters_.non_finite_state; break;
      case StepStatus::OUT_OF_RANGE: ++counters_.out_of_range; break;
      case StepStatus::NON_FINITE_REFERENCE: ++counters_.non_finite_reference; break;
      case StepStatus::TIME_JUMP: ++counters_.time_jump; break;
      default: ++counters_.non_finite_torque; break;
    }
    send_safe(tau);
    status_ = status;
    return status;
  }
  if (spec_.limits.limited) apply_limits(spec_.limits, tau_law_, spec_.dt, tau_sent_); else tau_sent_ = tau_law_;
  tau = tau_sent_;
  if (gap_ >= 2) {
    status = StepStatus::LATE;
    ++counters_.late;
    counters_.missed_periods += gap_ - 1;
  }
  started_ = have_good_ = true;
  t_good_ = t;
  q_good_ = q_;
  gap_ = 1;
  pending_ = true;
  status_ = status;
  return status;
}

void ControllerStep::adapt() noexcept {
  if (!pending_) return;
  pending_ = false;
  if (spec_.adapt) controller_->update(t_, q_, v_, ref_, tau_law_);
}

void ControllerStep::resume(double t) noexcept {
  latched_ = false;
  if (started_ && std::isfinite(t)) t_good_ = t - spec_.dt;
  else started_ = false;  // no clock yet (or no usable t): the next step starts it
}

ControllerState ControllerStep::state() const { return controller_.final_state(); }

void ControllerStep::restore(const ControllerState& state) { controller_.restore(state); }

int ControllerStep::gain_width() const { return controller_->gain_width(); }

void ControllerStep::log_gains(double* row) const { controller_->log_gains(row); }

}  // namespace nnsmc

// ---- The plant link's transports. ----

namespace nnsmc {

namespace {

std::int64_t monotonic_ns() noexcept {
  timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1000000000 + now.tv_nsec;
}

// Sleep on the futex word while it holds `expected`, at most `timeout_ns` (< 0: no bound). Not the
// private futex: the word may live in a segment other processes map.
void futex_wait(std::atomic<std::uint32_t>& word, std::uint32_t expected, std::int64_t timeout_ns) noexcept {
  timespec relative{static_cast<time_t>(timeout_ns / 1000000000), static_cast<long>(timeout_ns % 1000000000)};
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAIT, expected,
          timeout_ns < 0 ? nullptr : &relative, nullptr, 0);
}

void futex_wake(std::atomic<std::uint32_t>& word) noexcept {
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAKE, INT_MAX, nullptr, nullptr, 0);
}

std::string system_error(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

void FrameSlot::write(const std::uint8_t* bytes, std::size_t count) noexcept {
  const std::uint32_t s = sequence.load(std::memory_order_relaxed);
  sequence.store(s + 1, std::memory_order_relaxed);  // odd: being written
  std::atomic_thread_fence(std::memory_order_release);
  for (std::size_t w = 0; w < kWords; ++w) {
    std::uint64_t word = 0;
    const std::size_t at = 8 * w;
    if (at < count) std::memcpy(&word, bytes + at, std::min<std::size_t>(8, count - at));
    words[w].store(word, std::memory_order_relaxed);
  }
  size.store(static_cast<std::uint32_t>(count), std::memory_order_relaxed);
  sequence.store(s + 2, std::memory_order_release);
  futex_wake(sequence);
}

std::size_t FrameSlot::read(std::uint8_t* bytes, std::uint32_t& last, std::int64_t timeout_ns) noexcept {
  const std::int64_t deadline = timeout_ns > 0 ? monotonic_ns() + timeout_ns : 0;
  for (;;) {
    const std::uint32_t s = sequence.load(std::memory_order_acquire);
    if ((s & 1u) == 0 && s != last) {
      const std::size_t count = size.load(std::memory_order_relaxed);
      std::uint64_t copy[kWords];
      for (std::size_t w = 0; w < kWords; ++w) copy[w] = words[w].load(std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (sequence.load(std::memory_order_relaxed) == s) {  // not written over meanwhile
        std::memcpy(bytes, copy, std::min(count, sizeof(copy)));
        last = s;
        return std::min(count, sizeof(copy));
      }
      continue;
    }
    if (s & 1u) {  // a writer is inside: it leaves within a few hundred nanoseconds
      std::this_thread::yield();
      continue;
    }
    if (timeout_ns == 0) return 0;
    std::int64_t remaining = -1;
    if (timeout_ns > 0) {
      remaining = deadline - monotonic_ns();
      if (remaining <= 0) return 0;
    }
    futex_wait(sequence, s, remaining);
  }
}

// ---- In-process and shared memory: two slots, one per direction. ----

namespace {

struct SlotPair {
  FrameSlot sensor, command;
};

class SlotControllerEnd final : public ControllerEnd {
 public:
  explicit SlotControllerEnd(SlotPair* slots) : slots_(slots) {}
  LinkRead read_sensor(SensorFrame& frame, std::int64_t timeout_ns) noexcept override {
    std::uint8_t bytes[FrameSlot::kWords * 8];
    const std::size_t size = slots_->sensor.read(bytes, last_, timeout_ns);
    if (size == 0) {
      ++counters_.timeouts;
      return LinkRead::TIMEOUT;
    }
    if (decode(bytes, size, frame) != FrameCheck::OK) {
      ++counters_.refused;
      return LinkRead::REFUSED;
    }
    ++counters_.received;
    return LinkRead::FRAME;
  }
  bool write_command(const CommandFrame& frame) noexcept override {
    std::uint8_t bytes[kCommandFrameBytes];
    encode(frame, bytes);
    slots_->command.write(bytes, sizeof(bytes));
    ++counters_.sent;
    return true;
  }
  const LinkCounters& counters() const noexcept override { return counters_; }

 private:
  SlotPair* slots_;
  std::uint32_t last_ = 0;  // 0: nothing read yet (a frame written before this end opened is new)
  LinkCounters counters_;
};

class SlotPlantEnd final : public PlantEnd {
 public:
  explicit SlotPlantEnd(SlotPair* slots) : slots_(slots) {}
  LinkRead read_command(CommandFrame& frame, std::int64_t timeout_ns) noexcept override {
    std::uint8_t bytes[FrameSlot::kWords * 8];
    const std::size_t size = slots_->command.read(bytes, last_, timeout_ns);
    if (size == 0) {
      ++counters_.timeouts;
      return LinkRead::TIMEOUT;
    }
    if (decode(bytes, size, frame) != FrameCheck::OK) {
      ++counters_.refused;
      return LinkRead::REFUSED;
    }
    ++counters_.received;
    return LinkRead::FRAME;
  }
  bool write_sensor(const SensorFrame& frame) noexcept override {
    std::uint8_t bytes[kSensorFrameBytes];
    encode(frame, bytes);
    slots_->sensor.write(bytes, sizeof(bytes));
    ++counters_.sent;
    return true;
  }
  const LinkCounters& counters() const noexcept override { return counters_; }

 private:
  SlotPair* slots_;
  std::uint32_t last_ = 0;  // 0: nothing read yet (a frame written before this end opened is new)
  LinkCounters counters_;
};

}  // namespace

struct InProcessLink::Ends {
  SlotPair slots;
  SlotControllerEnd controller{&slots};
  SlotPlantEnd plant{&slots};
};

InProcessLink::InProcessLink() : ends_(std::make_unique<Ends>()) {}
InProcessLink::~InProcessLink() = default;
ControllerEnd& InProcessLink::controller() { return ends_->controller; }
PlantEnd& InProcessLink::plant() { return ends_->plant; }

namespace {

// The shared segment: a header naming the layout and its owner, then the two slots.
struct Segment {
  static constexpr std::uint64_t kMagic = 0x4B4E494C534E4E31ull;  // "1NNSLINK"
  std::uint64_t magic;
  std::uint32_t version, frame_bytes;
  std::atomic<std::int32_t> owner;  // the plant server's pid
  SlotPair slots;
};

std::string segment_name(const std::string& name) {
  if (name.empty() || name.size() > 200 || name.find('/') != std::string::npos)
    throw LinkError("shm:" + name + ": a shared-memory name is 1 to 200 characters without '/'; give e.g. shm:nnsmc");
  return "/" + name;
}

class SharedMemory {
 public:
  // The plant creates (or takes over) the segment, the controller opens it.
  SharedMemory(const std::string& name, bool create) : path_(segment_name(name)), owner_(create) {
    int fd = -1;
    if (create) {
      fd = shm_open(path_.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
      if (fd < 0 && errno == EEXIST) {
        take_over(name);
        fd = shm_open(path_.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
      }
      if (fd < 0) throw LinkError(system_error(("shm:" + name + ": cannot create the segment").c_str()));
      if (ftruncate(fd, sizeof(Segment)) != 0) {
        const std::string message = system_error(("shm:" + name + ": cannot size the segment").c_str());
        close(fd);
        shm_unlink(path_.c_str());
        throw LinkError(message);
      }
    } else {
      fd = shm_open(path_.c_str(), O_RDWR, 0);
      if (fd < 0)
        throw LinkError("shm:" + name + ": no plant server has this segment (" + std::strerror(errno) +
                        "); start one first (nnsmc-pin serve-plant --link shm:" + name + ")");
      struct stat info;
      if (fstat(fd, &info) != 0 || static_cast<std::size_t>(info.st_size) < sizeof(Segment)) {
        close(fd);
        throw LinkError("shm:" + name + ": the segment is not a plant link's (too small); remove /dev/shm/" + name);
      }
    }
    void* memory = mmap(nullptr, sizeof(Segment), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    close(fd);
    if (memory == MAP_FAILED) {
      if (create) shm_unlink(path_.c_str());
      throw LinkError(system_error(("shm:" + name + ": cannot map the segment").c_str()));
    }
    segment_ = static_cast<Segment*>(memory);
    if (create) {
      new (memory) Segment{Segment::kMagic, kLinkVersion, static_cast<std::uint32_t>(kSensorFrameBytes), {0}, {}};
      segment_->owner.store(static_cast<std::int32_t>(getpid()), std::memory_order_release);
    } else if (segment_->magic != Segment::kMagic || segment_->version != kLinkVersion) {
      munmap(memory, sizeof(Segment));
      throw LinkError("shm:" + name + ": the segment is not a version-" + std::to_string(kLinkVersion) +
                      " plant link's; stop what made it, or remove /dev/shm/" + name);
    }
  }
  ~SharedMemory() {
    munmap(segment_, sizeof(Segment));
    if (owner_) shm_unlink(path_.c_str());
  }
  SharedMemory(const SharedMemory&) = delete;
  SharedMemory& operator=(const SharedMemory&) = delete;
  SlotPair* slots() { return &segment_->slots; }

 private:
  // The name exists: refuse it if its owner lives, else remove it (a server that died left it).
  void take_over(const std::string& name) {
    const int fd = shm_open(path_.c_str(), O_RDONLY, 0);
    std::int32_t pid = 0;
    if (fd >= 0) {
      struct stat info;
      if (fstat(fd, &info) == 0 && static_cast<std::size_t>(info.st_size) >= sizeof(Segment)) {
        void* memory = mmap(nullptr, sizeof(Segment), PROT_READ, MAP_SHARED, fd, 0);
        if (memory != MAP_FAILED) {
          const Segment* old = static_cast<const Segment*>(memory);
          if (old->magic == Segment::kMagic) pid = old->owner.load(std::memory_order_acquire);
          munmap(memory, sizeof(Segment));
        }
      }
      close(fd);
    }
    if (pid > 0 && pid != getpid() && (kill(pid, 0) == 0 || errno == EPERM))
      throw LinkError("shm:" + name + ": the name is held by a live plant server (pid " + std::to_string(pid) +
                      "); stop it or choose another name");
    shm_unlink(path_.c_str());
  }

  std::string path_;
  bool owner_;
  Segment* segment_ = nullptr;
};

class SharedMemoryPlant final : public PlantEnd {
 public:
  explicit SharedMemoryPlant(const std::string& name) : memory_(name, true), end_(memory_.slots()) {}
  LinkRead read_command(CommandFrame& f, std::int64_t timeout_ns) noexcept override {
    return end_.read_command(f, timeout_ns);
  }
  bool write_sensor(const SensorFrame& f) noexcept override { return end_.write_sensor(f); }
  const LinkCounters& counters() const noexcept override { return end_.counters(); }

 private:
  SharedMemory memory_;
  SlotPlantEnd end_;
};

class SharedMemoryController final : public ControllerEnd {
 public:
  explicit SharedMemoryController(const std::string& name) : memory_(name, false), end_(memory_.slots()) {}
  LinkRead read_sensor(SensorFrame& f, std::int64_t timeout_ns) noexcept override {
    return end_.read_sensor(f, timeout_ns);
  }
  bool write_command(const CommandFrame& f) noexcept override { return end_.write_command(f); }
  const LinkCounters& counters() const noexcept override { return end_.counters(); }

 private:
  SharedMemory memory_;
  SlotControllerEnd end_;
};

// ---- UDP on localhost. ----

class UdpSocket {
 public:
  UdpSocket(int own_port, int peer_port, const char* side) {
    for (int port : {own_port, peer_port})
      if (port < 1 || port > 65535)
        throw LinkError("udp: port " + std::to_string(port) + " is not in 1..65535; give e.g. udp:47000");
    fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw LinkError(system_error("udp: cannot open a socket"));
    sockaddr_in own{};
    own.sin_family = AF_INET;
    own.sin_port = htons(static_cast<std::uint16_t>(own_port));
    own.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(fd_, reinterpret_cast<const sockaddr*>(&own), sizeof(own)) != 0) {
      const int error = errno;
      close(fd_);
      throw LinkError("udp: the " + std::string(side) + "'s port " + std::to_string(own_port) +
                      " on 127.0.0.1 cannot be bound (" + std::strerror(error) + "); " +
                      (error == EADDRINUSE ? "another process uses it: stop it or choose other ports"
                                           : "choose other ports"));
    }
    peer_.sin_family = AF_INET;
    peer_.sin_port = htons(static_cast<std::uint16_t>(peer_port));
    peer_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~UdpSocket() { close(fd_); }
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  bool send(const std::uint8_t* bytes, std::size_t size, LinkCounters& counters) noexcept {
    const ssize_t sent = sendto(fd_, bytes, size, 0, reinterpret_cast<const sockaddr*>(&peer_), sizeof(peer_));
    if (sent == static_cast<ssize_t>(size)) {
      ++counters.sent;
      return true;
    }
    ++counters.send_failures;  // a full buffer (EAGAIN), or no one on the peer's port yet (ECONNREFUSED)
    return false;
  }

  // Every datagram waiting, the newest accepted one kept: FRAME, REFUSED (only refused ones) or TIMEOUT.
  template <class Frame>
  LinkRead receive(Frame& frame, std::int64_t timeout_ns, LinkCounters& counters) noexcept {
    const std::int64_t deadline = timeout_ns > 0 ? monotonic_ns() + timeout_ns : 0;
    for (;;) {
      bool accepted = false, refused = false;
      for (;;) {
        std::uint8_t bytes[kSensorFrameBytes + 1];  // one byte more: an oversized datagram shows
        const ssize_t size = recv(fd_, bytes, sizeof(bytes), MSG_TRUNC);
        if (size < 0) {
          if (errno == EINTR) continue;
          break;  // EAGAIN: drained (ECONNREFUSED from an earlier send is dropped the same way)
        }
        if (decode(bytes, static_cast<std::size_t>(size), frame) == FrameCheck::OK) {
          accepted = true;
          ++counters.received;
        } else {
          refused = true;
          ++counters.refused;
        }
      }
      if (accepted) return LinkRead::FRAME;
      if (refused) return LinkRead::REFUSED;
      if (timeout_ns == 0) break;
      timespec wait{};
      if (timeout_ns > 0) {
        const std::int64_t remaining = deadline - monotonic_ns();
        if (remaining <= 0) break;
        wait = timespec{static_cast<time_t>(remaining / 1000000000), static_cast<long>(remaining % 1000000000)};
      }
      pollfd request{fd_, POLLIN, 0};
      ppoll(&request, 1, timeout_ns < 0 ? nullptr : &wait, nullptr);  // to the nanosecond, unlike poll
    }
    ++counters.timeouts;
    return LinkRead::TIMEOUT;
  }

 private:
  int fd_ = -1;
  sockaddr_in peer_{};
};

class UdpPlant final : public PlantEnd {
 public:
  UdpPlant(int plant_port, int controller_port) : socket_(plant_port, controller_port, "plant") {}
  LinkRead read_command(CommandFrame& f, std::int64_t timeout_ns) noexcept override {
    return socket_.receive(f, timeout_ns, counters_);
  }
  bool write_sensor(const SensorFrame& f) noexcept override {
    std::uint8_t bytes[kSensorFrameBytes];
    encode(f, bytes);
    return socket_.send(bytes, sizeof(bytes), counters_);
  }
  const LinkCounters& counters() const noexcept override { return counters_; }

 private:
  UdpSocket socket_;
  LinkCounters counters_;
};

class UdpController final : public ControllerEnd {
 public:
  UdpController(int plant_port, int controller_port) : socket_(controller_port, plant_port, "controller") {}
  LinkRead read_sensor(SensorFrame& f, std::int64_t timeout_ns) noexcept override {
    return socket_.receive(f, timeout_ns, counters_);
  }
  bool write_command(const CommandFrame& f) noexcept override {
    std::uint8_t bytes[kCommandFrameBytes];
    encode(f, bytes);
    return socket_.send(bytes, sizeof(bytes), counters_);
  }
  const LinkCounters& counters() const noexcept override { return counters_; }

 private:
  UdpSocket socket_;
  LinkCounters counters_;
};

// "udp:PORT" or "udp:PLANT:CONTROLLER" into the two ports.
void udp_ports(const std::string& address, int& plant_port, int& controller_port) {
  const std::string rest = address.substr(4);
  const std::size_t colon = rest.find(':');
  auto number = [&](const std::string& text) {
    std::size_t used = 0;
    int value = 0;
    try {
      value = std::stoi(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != text.size() || text.empty())
      throw LinkError("link address " + address + ": '" + text + "' is not a port number; give udp:47000");
    return value;
  };
  plant_port = number(rest.substr(0, colon));
  controller_port = colon == std::string::npos ? plant_port + 1 : number(rest.substr(colon + 1));
}

[[noreturn]] void bad_address(const std::string& address) {
  throw LinkError("link address '" + address + "' is neither shm:NAME nor udp:PORT (or udp:PLANT_PORT:CONTROLLER_PORT)");
}

}  // namespace

std::unique_ptr<PlantEnd> shared_memory_plant(const std::string& name) {
  return std::make_unique<SharedMemoryPlant>(name);
}
std::unique_ptr<ControllerEnd> shared_memory_controller(const std::string& name) {
  return std::make_unique<SharedMemoryController>(name);
}
std::unique_ptr<PlantEnd> udp_plant(int plant_port, int controller_port) {
  return std::make_unique<UdpPlant>(plant_port, controller_port);
}
std::unique_ptr<ControllerEnd> udp_controller(int plant_port, int controller_port) {
  return std::make_unique<UdpController>(plant_port, controller_port);
}

std::unique_ptr<PlantEnd> open_plant_end(const std::string& address) {
  if (address.rfind("shm:", 0) == 0) return shared_memory_plant(address.substr(4));
  if (address.rfind("udp:", 0) != 0) bad_address(address);
  int plant_port = 0, controller_port = 0;
  udp_ports(address, plant_port, controller_port);
  return udp_plant(plant_port, controller_port);
}

std::unique_ptr<ControllerEnd> open_controller_end(const std::string& address) {
  if (address.rfind("shm:", 0) == 0) return shared_memory_controller(address.substr(4));
  if (address.rfind("udp:", 0) != 0) bad_address(address);
  int plant_port = 0, controller_port = 0;
  udp_ports(address, plant_port, controller_port);
  return udp_controller(plant_port, controller_port);
}

// ---- The plant server. ----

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
        if (command_.sequence == static_cast<std::uint64_t>(k) && command_.n == n_) return true;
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

  // Frame k at k's deadline; its answer awaited until half a period later; then hold, advance, and
  // sleep to the next deadline. The first answer is awaited without the clock (command_timeout).
  void real_time() {
    const std::int64_t period_ns = seconds_ns(run_.dt);
    const std::int64_t timeout = seconds_ns(spec_.command_timeout);
    plant_.measure(0);
    send(0, plant_.q_read(), plant_.v_read(), 0);
    if (!await(0, timeout > 0 ? monotonic_ns() + timeout : 0, true)) return finish(static_cast<ServeEnd>(result_.end));
    held_ = command_;
    std::int64_t deadline = monotonic_ns();
    long missed = 0;
    for (long k = 0; k < run_.steps; ++k) {
      if (cancelled()) return finish(ServeEnd::CANCELLED);
      if (k > 0) {
        plant_.measure(k);
        send(k, plant_.q_read(), plant_.v_read(), 0);
        const std::int64_t until = deadline + period_ns / 2;
        bool fresh = false;
        for (std::int64_t remaining = until - monotonic_ns(); remaining > 0; remaining = until - monotonic_ns()) {
          if (link_.read_command(command_, remaining) != LinkRead::FRAME) continue;
          if (command_.sequence == static_cast<std::uint64_t>(k) && command_.n == n_) {
            fresh = true;
            break;
          }
          ++result_.stale_commands;  // an old sequence: the controller's clock is not advancing
        }
        if (fresh) {
          held_ = command_;
          missed = 0;
        } else {
          ++result_.missed_commands;
          if (++missed > spec_.watchdog_periods && !latched_) {
            latched_ = true;
            result_.safe_since = k;
            result_.watchdog_trips = 1;
          }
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
