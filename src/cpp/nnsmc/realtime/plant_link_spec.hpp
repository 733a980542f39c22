// The plant link's records: the two frames a controller and a plant exchange every control period, the
// result of reading one, and the link's counters, with their field lists: declarations only. The codec and
// the transports are nnsmc/realtime/plant_link.hpp; the Python codec of the same layout is
// nnsmc_pin/realtime/frames.py.
//
// The wire format (version 1), little-endian, fixed size whatever n (entries n.. of each array are zero):
//
//   sensor frame, 536 bytes (plant -> controller)      command frame, 152 bytes (controller -> plant)
//   off  size  field                                   off  size  field
//     0   4    magic  "NNSS" (0x53534E4E as u32)         0   4    magic  "NNSC" (0x43534E4E as u32)
//     4   2    version (u16) = 1                         4   2    version (u16) = 1
//     6   1    n, joints (u8), 1..16                     6   1    n, joints (u8), 1..16
//     7   1    flags (u8): SensorFlag bits               7   1    flags (u8): CommandFlag bits
//     8   8    sequence (u64): the period k              8   8    sequence (u64): echoes the sensor frame's
//    16   8    t (f64) [s]: the plant's time k dt       16   4    status (i32): the controller step's status
//    24 128    q[16] (f64) [rad], measured              20   4    reserved (u32) = 0
//   152 128    v[16] (f64) [rad/s], measured            24 128    tau[16] (f64) [N m], the command
//   280 128    p_a[16] (f64) [Pa], chamber a            152       end
//   408 128    p_b[16] (f64) [Pa], chamber b
//   536        end
//
// A frame whose size, magic, version, n, flags or reserved word is not one of these is refused (decode
// returns why; the transports count it and never hand it on). Values are not checked here: a NaN q is
// a frame, and the controller step's guard is what treats it as a fault.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "nnsmc/fields.hpp"

namespace nnsmc {

constexpr int kMaxLinkJoints = 16;
constexpr std::uint16_t kLinkVersion = 1;
constexpr std::uint32_t kSensorMagic = 0x53534E4Eu;   // the bytes "NNSS"
constexpr std::uint32_t kCommandMagic = 0x43534E4Eu;  // the bytes "NNSC"
constexpr std::size_t kSensorFrameBytes = 536;
constexpr std::size_t kCommandFrameBytes = 152;

// The sensor frame's flags.
enum SensorFlag : std::uint8_t {
  SENSOR_PRESSURES = 1,  // p_a, p_b hold the chambers' pressures (a hydraulic plant)
  SENSOR_SAFE = 2,       // the plant is in its safe state (latched by its watchdog or asked by a SAFE command)
  SENSOR_FAULT = 4,      // the plant failed (a step that did not converge, a state outside its limits)
  SENSOR_END = 8,        // the last frame of the run: the plant stops after sending it
};
constexpr std::uint8_t kSensorFlags = SENSOR_PRESSURES | SENSOR_SAFE | SENSOR_FAULT | SENSOR_END;

// The command frame's flags.
enum CommandFlag : std::uint8_t {
  COMMAND_SAFE = 1,  // the controller asks for the safe state (tau is then its own safe torque)
  COMMAND_STOP = 2,  // end of the run: the plant answers with a frame flagged SENSOR_END and stops
};
constexpr std::uint8_t kCommandFlags = COMMAND_SAFE | COMMAND_STOP;

using LinkArray = std::array<double, kMaxLinkJoints>;

struct SensorFrame {
  std::uint8_t n = 0, flags = 0;
  std::uint64_t sequence = 0;
  double t = 0.0;
  LinkArray q{}, v{}, p_a{}, p_b{};
};
NNSMC_FIELDS(SensorFrame, n, flags, sequence, t, q, v, p_a, p_b)

struct CommandFrame {
  std::uint8_t n = 0, flags = 0;
  std::uint64_t sequence = 0;
  std::int32_t status = 0;
  LinkArray tau{};
};
NNSMC_FIELDS(CommandFrame, n, flags, sequence, status, tau)

// Why decode refused a frame (OK: it did not).
enum class FrameCheck : int { OK = 0, SIZE = 1, MAGIC = 2, VERSION = 3, JOINTS = 4, FLAGS = 5, RESERVED = 6 };

// What a read gave: a new frame, nothing within the timeout, or only bytes that were refused (counted).
enum class LinkRead : int { FRAME = 0, TIMEOUT = 1, REFUSED = 2 };

// One end's counts since its construction.
struct LinkCounters {
  long sent = 0;           // frames written
  long send_failures = 0;  // frames a full socket buffer did not take (UDP)
  long received = 0;       // frames read and accepted
  long refused = 0;        // frames refused by decode
  long timeouts = 0;       // reads that found no frame within their timeout
};
NNSMC_FIELDS(LinkCounters, sent, send_failures, received, refused, timeouts)

}  // namespace nnsmc
