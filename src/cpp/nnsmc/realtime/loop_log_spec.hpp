// The layout of a loop's log file and its ring (loop_log.hpp): declarations only. Twin of
// realtime/loop_log.py, which reads both into a SimulationResult.
//
// The log is a file of fixed-width rows of doubles after a 64-byte header; the rows not yet in it
// wait in a ring, a memory-mapped file beside it (<log>.ring) of the same header, two counters and
// `capacity` rows. The loop writes a row into the ring and publishes it (`written`); a writer thread
// appends the published rows to the log with write(2) and records how far it got (`drained`). Both
// live in the page cache, so a process killed with -9 loses no published row: the reader takes the
// log's whole rows, then the ring's rows after them.
#pragma once

#include <cstdint>

#include "nnsmc/fields.hpp"

namespace nnsmc {

// The 64 bytes that open the log and the ring, little-endian.
struct LoopLogHeader {
  char magic[8];           // "NNSMCLOG" (the log) or "NNSMCRNG" (the ring)
  std::uint32_t version;   // kLoopLogVersion
  std::uint32_t width;     // doubles per row
  std::uint32_t joints;    // n
  std::uint32_t gains;     // adapted-gain columns
  double period;           // the control period [s]
  std::uint64_t capacity;  // rows in the ring (0 in the log)
  std::uint8_t reserved[24];
};
static_assert(sizeof(LoopLogHeader) == 64, "the log's header is 64 bytes");

constexpr std::uint32_t kLoopLogVersion = 1;

// A row's columns, in order: index (the row's number from 0), sequence (the sensor frame's),
// t [s] (the frame's), status (the step's StepStatus, or -1 for a period without a frame), flags
// (the command's), wake latency [s], compute time [s], then q, v (as read), q_d, q_d', the law's
// torque, the torque sent (each n), and the adapted gains (`gains` columns, the step's log_gains).
constexpr std::uint32_t kLoopLogScalars = 7;
inline std::uint32_t loop_log_width(std::uint32_t n, std::uint32_t gains) { return kLoopLogScalars + 6 * n + gains; }

// What the writer did by the end of a loop.
struct LoopLogStats {
  long written = 0;  // rows the loop published
  long dropped = 0;  // rows refused because the ring was full (the writer fell behind)
  long drained = 0;  // rows the writer appended to the log
  long write_errors = 0;  // failed write calls (each retried, at the same place, 2 ms later)
};
NNSMC_FIELDS(LoopLogStats, written, dropped, drained, write_errors)

}  // namespace nnsmc
