// The pressure sensors' noise: SplitMix64 counters through Box-Muller. Twin of
// plant/hydraulics/sensor_noise.py, where the sequence is defined.
#pragma once

#include <cmath>
#include <cstdint>

namespace nnsmc {

inline std::uint64_t splitmix64(std::uint64_t value) {
  std::uint64_t z = value + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// sensor_noise.uniform: (0, 1), 53 bits.
inline double noise_uniform(std::uint64_t seed, std::uint64_t counter) {
  const std::uint64_t bits = splitmix64(seed * 0x9E3779B97F4A7C15ULL + counter) >> 11;
  return (static_cast<double>(bits) + 0.5) * 0x1p-53;
}

// sensor_noise.standard_normal.
inline double noise_normal(std::uint64_t seed, std::uint64_t counter) {
  const double u_1 = noise_uniform(seed, 2 * counter), u_2 = noise_uniform(seed, 2 * counter + 1);
  return std::sqrt(-2.0 * std::log(u_1)) * std::cos(6.283185307179586 * u_2);
}

}  // namespace nnsmc
