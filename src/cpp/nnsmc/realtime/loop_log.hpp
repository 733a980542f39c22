// The loop's log: a single-producer ring in a memory-mapped file, drained by a writer thread into the
// log file (the layout: loop_log_spec.hpp). row() and publish() allocate nothing and make no system
// call; the mapping is populated at construction (MAP_POPULATE) and, when the loop's mlockall is
// granted, locked, so that they cause no page fault. Twin of realtime/loop_log.py (the reader).
#pragma once

#include "nnsmc/api.hpp"

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "nnsmc/realtime/loop_log_spec.hpp"

namespace nnsmc {

class NNSMC_API LoopLog {
 public:
  // Create (truncate) `path` and `path`.ring for rows of loop_log_width(joints, gains) doubles;
  // std::runtime_error naming the path if either cannot be created or mapped.
  LoopLog(const std::string& path, std::uint32_t joints, std::uint32_t gains, double period,
          std::uint64_t capacity = 1 << 14);
  ~LoopLog();  // close(): drain everything, remove the ring file
  LoopLog(const LoopLog&) = delete;
  LoopLog& operator=(const LoopLog&) = delete;

  std::uint32_t width() const { return width_; }

  // The next row to fill in place (width() doubles), then publish() it; or null when the ring is
  // full (the writer fell behind): that row is dropped and counted, and is not published.
  double* row() noexcept;
  void publish() noexcept;

  // Stop the writer after it has drained every published row; remove the ring. Idempotent.
  void close();

  LoopLogStats stats() const noexcept;

 private:
  struct Counters {  // in the ring's mapping, after its header
    std::atomic<std::uint64_t> written;
    std::atomic<std::uint64_t> drained;
  };
  void drain_loop();
  bool drain_once();

  std::string path_, ring_path_;
  std::uint32_t width_;
  std::uint64_t capacity_;
  int log_fd_ = -1, ring_fd_ = -1;
  void* map_ = nullptr;
  size_t map_bytes_ = 0;
  Counters* counters_ = nullptr;
  double* rows_ = nullptr;
  std::uint64_t next_ = 0;  // the producer's next row (its own copy of `written`)
  long dropped_ = 0, final_drained_ = 0;
  std::atomic<long> write_errors_{0};
  std::atomic<bool> stop_{false};
  bool closed_ = false;
  std::thread writer_;
};

}  // namespace nnsmc
