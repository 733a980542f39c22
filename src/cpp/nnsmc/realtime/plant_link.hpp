// The plant link: the frames' codec (the layout is documented in plant_link_spec.hpp) and the transports
// that carry them between a controller and a plant, in-process, over POSIX shared memory and over UDP on
// localhost. Twin of nnsmc_pin/realtime/plant_link.py (the Python face) and frames.py (the Python codec).
//
// Every transport has the same two ends. A read returns the newest frame written since the last read (a
// frame written over before it was read is lost, as a real sensor's sample: the sequence numbers show the
// gap), waiting at most `timeout_ns` for one: 0 polls, < 0 waits without bound. Reads and writes are
// noexcept and allocate nothing; what can fail at run time is counted (LinkCounters) and returned, never
// thrown. Construction allocates and may throw LinkError (a name taken, a port busy, a bad address).
// The definitions are in plant_link.cpp (the slots, in-process, shared memory, the addresses) and
// udp_link.cpp.
#pragma once

#include "nnsmc/api.hpp"

#include <time.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

#include "nnsmc/realtime/plant_link_spec.hpp"

namespace nnsmc {

// The monotonic clock [ns], the links' and the plant server's time base.
inline std::int64_t monotonic_ns() noexcept {
  timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1000000000 + now.tv_nsec;
}

// ---- The codec: explicit little-endian bytes, whatever the host's order. ----

namespace wire {
inline void put_u16(std::uint8_t* p, std::uint16_t x) noexcept {
  p[0] = static_cast<std::uint8_t>(x);
  p[1] = static_cast<std::uint8_t>(x >> 8);
}
inline void put_u32(std::uint8_t* p, std::uint32_t x) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(x >> (8 * i));
}
inline void put_u64(std::uint8_t* p, std::uint64_t x) noexcept {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(x >> (8 * i));
}
inline void put_f64(std::uint8_t* p, double x) noexcept {
  std::uint64_t bits;
  std::memcpy(&bits, &x, 8);
  put_u64(p, bits);
}
inline std::uint16_t get_u16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  std::uint32_t x = 0;
  for (int i = 0; i < 4; ++i) x |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return x;
}
inline std::uint64_t get_u64(const std::uint8_t* p) noexcept {
  std::uint64_t x = 0;
  for (int i = 0; i < 8; ++i) x |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return x;
}
inline double get_f64(const std::uint8_t* p) noexcept {
  const std::uint64_t bits = get_u64(p);
  double x;
  std::memcpy(&x, &bits, 8);
  return x;
}
inline void put_array(std::uint8_t* p, const LinkArray& a) noexcept {
  for (int i = 0; i < kMaxLinkJoints; ++i) put_f64(p + 8 * i, a[i]);
}
inline void get_array(const std::uint8_t* p, LinkArray& a) noexcept {
  for (int i = 0; i < kMaxLinkJoints; ++i) a[i] = get_f64(p + 8 * i);
}
// The header both frames share: magic, version, n, flags, sequence.
inline FrameCheck check_header(const std::uint8_t* p, std::size_t size, std::size_t expected, std::uint32_t magic,
                               std::uint8_t known_flags) noexcept {
  if (size != expected) return FrameCheck::SIZE;
  if (get_u32(p) != magic) return FrameCheck::MAGIC;
  if (get_u16(p + 4) != kLinkVersion) return FrameCheck::VERSION;
  if (p[6] < 1 || p[6] > kMaxLinkJoints) return FrameCheck::JOINTS;
  if (p[7] & ~known_flags) return FrameCheck::FLAGS;
  return FrameCheck::OK;
}
}  // namespace wire

// The 536 bytes of a sensor frame into `out`.
inline void encode(const SensorFrame& f, std::uint8_t* out) noexcept {
  wire::put_u32(out, kSensorMagic);
  wire::put_u16(out + 4, kLinkVersion);
  out[6] = f.n;
  out[7] = f.flags;
  wire::put_u64(out + 8, f.sequence);
  wire::put_f64(out + 16, f.t);
  wire::put_array(out + 24, f.q);
  wire::put_array(out + 152, f.v);
  wire::put_array(out + 280, f.p_a);
  wire::put_array(out + 408, f.p_b);
}

// The 152 bytes of a command frame into `out`.
inline void encode(const CommandFrame& f, std::uint8_t* out) noexcept {
  wire::put_u32(out, kCommandMagic);
  wire::put_u16(out + 4, kLinkVersion);
  out[6] = f.n;
  out[7] = f.flags;
  wire::put_u64(out + 8, f.sequence);
  wire::put_u32(out + 16, static_cast<std::uint32_t>(f.status));
  wire::put_u32(out + 20, 0u);
  wire::put_array(out + 24, f.tau);
}

// A sensor frame from `size` bytes; `out` is written only when the frame is accepted (OK).
inline FrameCheck decode(const std::uint8_t* bytes, std::size_t size, SensorFrame& out) noexcept {
  const FrameCheck check = wire::check_header(bytes, size, kSensorFrameBytes, kSensorMagic, kSensorFlags);
  if (check != FrameCheck::OK) return check;
  out.n = bytes[6];
  out.flags = bytes[7];
  out.sequence = wire::get_u64(bytes + 8);
  out.t = wire::get_f64(bytes + 16);
  wire::get_array(bytes + 24, out.q);
  wire::get_array(bytes + 152, out.v);
  wire::get_array(bytes + 280, out.p_a);
  wire::get_array(bytes + 408, out.p_b);
  return FrameCheck::OK;
}

// A command frame from `size` bytes; `out` is written only when the frame is accepted (OK).
inline FrameCheck decode(const std::uint8_t* bytes, std::size_t size, CommandFrame& out) noexcept {
  const FrameCheck check = wire::check_header(bytes, size, kCommandFrameBytes, kCommandMagic, kCommandFlags);
  if (check != FrameCheck::OK) return check;
  if (wire::get_u32(bytes + 20) != 0u) return FrameCheck::RESERVED;
  out.n = bytes[6];
  out.flags = bytes[7];
  out.sequence = wire::get_u64(bytes + 8);
  out.status = static_cast<std::int32_t>(wire::get_u32(bytes + 16));
  wire::get_array(bytes + 24, out.tau);
  return FrameCheck::OK;
}

// ---- The two ends of every transport. ----

// What a controller holds: sensor frames in, command frames out.
class NNSMC_API ControllerEnd {
 public:
  virtual ~ControllerEnd() = default;
  virtual LinkRead read_sensor(SensorFrame& frame, std::int64_t timeout_ns) noexcept = 0;
  virtual bool write_command(const CommandFrame& frame) noexcept = 0;  // false: not sent (counted)
  virtual const LinkCounters& counters() const noexcept = 0;
};

// What a plant holds: command frames in, sensor frames out.
class NNSMC_API PlantEnd {
 public:
  virtual ~PlantEnd() = default;
  virtual LinkRead read_command(CommandFrame& frame, std::int64_t timeout_ns) noexcept = 0;
  virtual bool write_sensor(const SensorFrame& frame) noexcept = 0;  // false: not sent (counted)
  virtual const LinkCounters& counters() const noexcept = 0;
};

// A transport that cannot be set up: the address, what went wrong and how to fix it (the Python face
// raises the project's LinkError with this message).
class NNSMC_API LinkError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One direction of a link: the newest frame's bytes under a sequence lock (odd while the one writer
// writes), whose counter is also the futex word readers sleep on. Standard layout and lock-free, so it
// lives in process memory (InProcessLink) or in a shared segment (the shared-memory transport) alike.
struct NNSMC_API FrameSlot {
  static constexpr std::size_t kWords = (kSensorFrameBytes + 7) / 8;
  std::atomic<std::uint32_t> sequence{0};
  std::atomic<std::uint32_t> size{0};
  std::atomic<std::uint64_t> words[kWords];

  FrameSlot() noexcept {
    for (auto& w : words) w.store(0, std::memory_order_relaxed);
  }
  // Publish `size` bytes and wake the readers.
  void write(const std::uint8_t* bytes, std::size_t size) noexcept;
  // The newest bytes published after `last` (the sequence the reader saw last, updated), within
  // timeout_ns (0: poll, < 0: no bound); the frame's size, 0 on a timeout.
  std::size_t read(std::uint8_t* bytes, std::uint32_t& last, std::int64_t timeout_ns) noexcept;
};
static_assert(std::atomic<std::uint32_t>::is_always_lock_free && std::atomic<std::uint64_t>::is_always_lock_free,
              "the frame slot must be lock-free to live in shared memory");

// Both ends in one process (tests, a single-process loop): two slots; the ends refer to the link.
class NNSMC_API InProcessLink {
 public:
  InProcessLink();
  ~InProcessLink();
  InProcessLink(const InProcessLink&) = delete;
  InProcessLink& operator=(const InProcessLink&) = delete;
  ControllerEnd& controller();
  PlantEnd& plant();

 private:
  struct Ends;
  std::unique_ptr<Ends> ends_;
};

// The plant's end over POSIX shared memory: creates the segment /NAME (shm_open, mode 0600) holding the
// two slots and the owner's pid, and removes the name at destruction. A name held by a live process is
// refused (LinkError); one left by a process that died (kill -9) is taken over.
NNSMC_API std::unique_ptr<PlantEnd> shared_memory_plant(const std::string& name);
// The controller's end: opens the segment a plant created (LinkError if there is none).
NNSMC_API std::unique_ptr<ControllerEnd> shared_memory_controller(const std::string& name);

// UDP on 127.0.0.1: the plant receives commands on plant_port and sends sensor frames to controller_port,
// the controller the other way round. Non-blocking sockets, poll for the timeouts; a port in use is a
// LinkError.
NNSMC_API std::unique_ptr<PlantEnd> udp_plant(int plant_port, int controller_port);
NNSMC_API std::unique_ptr<ControllerEnd> udp_controller(int plant_port, int controller_port);

// From an address: "shm:NAME" or "udp:PORT" (the plant on PORT, the controller on PORT + 1) or
// "udp:PLANT_PORT:CONTROLLER_PORT". LinkError for any other.
NNSMC_API std::unique_ptr<PlantEnd> open_plant_end(const std::string& address);
NNSMC_API std::unique_ptr<ControllerEnd> open_controller_end(const std::string& address);

}  // namespace nnsmc
