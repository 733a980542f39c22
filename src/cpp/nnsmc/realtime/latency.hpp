// Latency statistics of a real-time loop without allocation after construction: a histogram of
// fixed 20 ns bins up to 1 ms and the exact maximum, so that p50, p99 and p99.9 over any run length
// cost 50,000 counters (400 kB), filled at construction; a quantile beyond 1 ms is reported as the
// maximum. Twin of realtime/latency.py (the record this fills: latency_spec.hpp).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "nnsmc/realtime/latency_spec.hpp"

namespace nnsmc {

class LatencyHistogram {
 public:
  static constexpr std::int64_t kBinNs = 20;
  static constexpr std::int64_t kBins = 50000;  // 1 ms

  LatencyHistogram() : bins_(kBins + 1, 0) {}

  void add(std::int64_t ns) noexcept {
    if (ns < 0) ns = 0;
    const std::int64_t bin = std::min(ns / kBinNs, kBins);
    ++bins_[static_cast<size_t>(bin)];
    ++count_;
    max_ = std::max(max_, ns);
    sum_ += static_cast<double>(ns);
  }

  // The upper edge of the bin that holds quantile p (0 < p <= 1) [s]; beyond 1 ms, the maximum.
  double quantile(double p) const noexcept {
    if (count_ == 0) return 0.0;
    const std::int64_t rank = static_cast<std::int64_t>(p * static_cast<double>(count_) + 0.5);
    std::int64_t seen = 0;
    for (std::int64_t b = 0; b < kBins; ++b) {
      seen += bins_[static_cast<size_t>(b)];
      if (seen >= std::max<std::int64_t>(rank, 1))
        return std::min(static_cast<double>((b + 1) * kBinNs), static_cast<double>(max_)) * 1e-9;
    }
    return static_cast<double>(max_) * 1e-9;
  }

  LatencySummary summary() const noexcept {
    LatencySummary s;
    s.count = count_;
    s.p50 = quantile(0.5);
    s.p99 = quantile(0.99);
    s.p999 = quantile(0.999);
    s.max = static_cast<double>(max_) * 1e-9;
    s.mean = count_ ? sum_ / static_cast<double>(count_) * 1e-9 : 0.0;
    s.over_1ms = bins_[static_cast<size_t>(kBins)];
    return s;
  }

 private:
  std::vector<std::int64_t> bins_;
  std::int64_t count_ = 0, max_ = 0;
  double sum_ = 0.0;
};

}  // namespace nnsmc
