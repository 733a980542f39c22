// The plant link's transports (nnsmc/realtime/plant_link.hpp): the frame slot under its sequence lock,
// the in-process link and POSIX shared memory, which carry frames in two slots, and the addresses. UDP
// is udp_link.cpp's. After construction nothing here allocates or throws.
#include <fcntl.h>
#include <linux/futex.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstring>
#include <new>
#include <string>
#include <thread>

#include "nnsmc/realtime/plant_link.hpp"

namespace nnsmc {

namespace {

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

// One end's read of a slot: the newest frame after `last`, decoded, counted (both ends' reads).
template <class Frame>
LinkRead read_slot(FrameSlot& slot, std::uint32_t& last, std::int64_t timeout_ns, Frame& frame,
                   LinkCounters& counters) noexcept {
  std::uint8_t bytes[FrameSlot::kWords * 8];
  const std::size_t size = slot.read(bytes, last, timeout_ns);
  if (size == 0) {
    ++counters.timeouts;
    return LinkRead::TIMEOUT;
  }
  if (decode(bytes, size, frame) != FrameCheck::OK) {
    ++counters.refused;
    return LinkRead::REFUSED;
  }
  ++counters.received;
  return LinkRead::FRAME;
}

// One end's write of a frame of `Bytes` bytes into a slot, counted.
template <std::size_t Bytes, class Frame>
bool write_slot(FrameSlot& slot, const Frame& frame, LinkCounters& counters) noexcept {
  std::uint8_t bytes[Bytes];
  encode(frame, bytes);
  slot.write(bytes, sizeof(bytes));
  ++counters.sent;
  return true;
}

class SlotControllerEnd final : public ControllerEnd {
 public:
  explicit SlotControllerEnd(SlotPair* slots) : slots_(slots) {}
  LinkRead read_sensor(SensorFrame& frame, std::int64_t timeout_ns) noexcept override {
    return read_slot(slots_->sensor, last_, timeout_ns, frame, counters_);
  }
  bool write_command(const CommandFrame& frame) noexcept override {
    return write_slot<kCommandFrameBytes>(slots_->command, frame, counters_);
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
    return read_slot(slots_->command, last_, timeout_ns, frame, counters_);
  }
  bool write_sensor(const SensorFrame& frame) noexcept override {
    return write_slot<kSensorFrameBytes>(slots_->sensor, frame, counters_);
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

}  // namespace nnsmc
