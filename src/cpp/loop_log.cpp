// The loop log's translation unit (realtime/loop_log.hpp): the ring in a memory-mapped file and its
// writer thread.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "nnsmc/realtime/loop_log.hpp"

namespace nnsmc {

namespace {

std::runtime_error system_error(const std::string& what, const std::string& path) {
  return std::runtime_error(what + " " + path + ": " + std::strerror(errno));
}

LoopLogHeader header_of(const char* magic, std::uint32_t width, std::uint32_t joints, std::uint32_t gains,
                        double period, std::uint64_t capacity) {
  LoopLogHeader h{};
  std::memcpy(h.magic, magic, 8);
  h.version = kLoopLogVersion;
  h.width = width;
  h.joints = joints;
  h.gains = gains;
  h.period = period;
  h.capacity = capacity;
  return h;
}

// `bytes` at `offset` (pwrite, resumed after a partial write); a retry after a failure writes the
// same rows at the same place, so the file never holds a row twice or out of place.
bool write_at(int fd, const void* data, size_t bytes, off_t offset) {
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t done = ::pwrite(fd, p, bytes, offset);
    if (done < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += done;
    bytes -= static_cast<size_t>(done);
    offset += done;
  }
  return true;
}

bool write_all(int fd, const void* data, size_t bytes) {
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t done = ::write(fd, p, bytes);
    if (done < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += done;
    bytes -= static_cast<size_t>(done);
  }
  return true;
}

}  // namespace

LoopLog::LoopLog(const std::string& path, std::uint32_t joints, std::uint32_t gains, double period,
                 std::uint64_t capacity)
    : path_(path), ring_path_(path + ".ring"), width_(loop_log_width(joints, gains)), capacity_(capacity) {
  if (capacity_ == 0) throw std::invalid_argument("the loop log's ring needs a capacity of at least one row");
  log_fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd_ < 0) throw system_error("cannot create the loop log", path_);
  const LoopLogHeader log_header = header_of("NNSMCLOG", width_, joints, gains, period, 0);
  if (!write_all(log_fd_, &log_header, sizeof log_header)) {
    ::close(log_fd_);
    throw system_error("cannot write the loop log", path_);
  }
  ring_fd_ = ::open(ring_path_.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (ring_fd_ < 0) {
    ::close(log_fd_);
    throw system_error("cannot create the loop log's ring", ring_path_);
  }
  map_bytes_ = sizeof(LoopLogHeader) + 64 + capacity_ * width_ * sizeof(double);
  if (::ftruncate(ring_fd_, static_cast<off_t>(map_bytes_)) != 0) {
    ::close(log_fd_);
    ::close(ring_fd_);
    throw system_error("cannot size the loop log's ring", ring_path_);
  }
  map_ = ::mmap(nullptr, map_bytes_, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_POPULATE, ring_fd_, 0);
  if (map_ == MAP_FAILED) {
    ::close(log_fd_);
    ::close(ring_fd_);
    throw system_error("cannot map the loop log's ring", ring_path_);
  }
  char* base = static_cast<char*>(map_);
  const LoopLogHeader ring_header = header_of("NNSMCRNG", width_, joints, gains, period, capacity_);
  std::memcpy(base, &ring_header, sizeof ring_header);
  counters_ = new (base + sizeof(LoopLogHeader)) Counters{};
  counters_->written.store(0, std::memory_order_relaxed);
  counters_->drained.store(0, std::memory_order_relaxed);
  rows_ = reinterpret_cast<double*>(base + sizeof(LoopLogHeader) + 64);
  writer_ = std::thread([this] { drain_loop(); });
}

LoopLog::~LoopLog() {
  try {
    close();
  } catch (...) {
  }
}

double* LoopLog::row() noexcept {
  if (next_ - counters_->drained.load(std::memory_order_acquire) >= capacity_) {
    ++dropped_;  // the writer fell behind: this row is lost, and counted
    return nullptr;
  }
  return rows_ + (next_ % capacity_) * width_;
}

void LoopLog::publish() noexcept {
  ++next_;
  counters_->written.store(next_, std::memory_order_release);
}

bool LoopLog::drain_once() {
  const std::uint64_t written = counters_->written.load(std::memory_order_acquire);
  std::uint64_t drained = counters_->drained.load(std::memory_order_relaxed);
  if (drained == written) return false;
  while (drained < written) {  // at most two contiguous pieces of the ring
    const std::uint64_t start = drained % capacity_;
    const std::uint64_t count = std::min(written - drained, capacity_ - start);
    const off_t offset = static_cast<off_t>(sizeof(LoopLogHeader) + drained * width_ * sizeof(double));
    if (!write_at(log_fd_, rows_ + start * width_, count * width_ * sizeof(double), offset)) {
      write_errors_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    drained += count;
    counters_->drained.store(drained, std::memory_order_release);
  }
  return true;
}

void LoopLog::drain_loop() {
  while (!stop_.load(std::memory_order_acquire)) {
    if (!drain_once()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  while (drain_once()) {
  }
}

void LoopLog::close() {
  if (closed_) return;
  closed_ = true;
  stop_.store(true, std::memory_order_release);
  if (writer_.joinable()) writer_.join();
  final_drained_ = static_cast<long>(counters_->drained.load());
  const bool complete = final_drained_ == static_cast<long>(counters_->written.load());
  ::fdatasync(log_fd_);
  ::close(log_fd_);
  ::munmap(map_, map_bytes_);
  ::close(ring_fd_);
  if (complete) ::unlink(ring_path_.c_str());  // else the reader recovers the ring's rows
}

LoopLogStats LoopLog::stats() const noexcept {
  LoopLogStats s;
  s.written = static_cast<long>(next_);
  s.dropped = dropped_;
  s.drained = closed_ ? final_drained_ : static_cast<long>(counters_->drained.load(std::memory_order_acquire));
  s.write_errors = write_errors_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace nnsmc
