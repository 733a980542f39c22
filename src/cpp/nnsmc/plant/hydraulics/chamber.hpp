// The actuator chambers: pressure build-up with a constant bulk modulus, and the clamps at tank and
// supply pressure. Twin of plant/hydraulics/chamber.py.
#pragma once

#include "../../hydraulics/chamber.hpp"

namespace nnsmc {

// pressure_rate: p' = beta / V (Q - V' - Q_leak) [Pa/s].
inline double pressure_rate(double bulk_modulus, double volume, double flow, double volume_rate,
                            double leakage) {
  return bulk_modulus / volume * (flow - volume_rate - leakage);
}

// clamped_rate: zero where the pressure sits at a bound and the rate points out.
inline double clamped_rate(double pressure, double rate, double low, double high) {
  const bool out = (pressure <= low && rate < 0.0) || (pressure >= high && rate > 0.0);
  return out ? 0.0 : rate;
}

}  // namespace nnsmc
