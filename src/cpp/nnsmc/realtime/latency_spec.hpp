// The record of a latency distribution (latency.hpp fills it): declarations only.
#pragma once

#include "nnsmc/fields.hpp"

namespace nnsmc {

// Quantiles of one timing of a loop [s]: to the 20 ns bin's upper edge, exact beyond 1 ms (the maximum).
struct LatencySummary {
  long count = 0;
  double p50 = 0.0, p99 = 0.0, p999 = 0.0, max = 0.0, mean = 0.0;
  long over_1ms = 0;  // samples beyond the histogram's 1 ms
};
NNSMC_FIELDS(LatencySummary, count, p50, p99, p999, max, mean, over_1ms)

}  // namespace nnsmc
