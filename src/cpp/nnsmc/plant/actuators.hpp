// Actuator limits: the torque the plant delivers for a command. Twin of plant/actuators.py.
#pragma once

#include <algorithm>

#include "nnsmc/plant/actuators_spec.hpp"

namespace nnsmc {

// ActuatorLimits.clip: clip(tau_cmd, -torque, torque).
inline void clip_torque(const ActuatorSpec& spec, const Vector& tau_cmd, Vector& out) {
  for (Eigen::Index i = 0; i < tau_cmd.size(); ++i)
    out[i] = std::min(std::max(tau_cmd[i], -spec.torque[i]), spec.torque[i]);
}

// ActuatorLimits.apply: the rate limit from the previous period's torque `tau` (updated in
// place), then the torque limit.
inline void apply_limits(const ActuatorSpec& spec, const Vector& tau_cmd, double dt, Vector& tau) {
  for (Eigen::Index i = 0; i < tau_cmd.size(); ++i) {
    double value = tau_cmd[i];
    if (spec.rate.size()) {
      const double step = spec.rate[i] * dt;
      value = std::min(std::max(value, tau[i] - step), tau[i] + step);
    }
    tau[i] = std::min(std::max(value, -spec.torque[i]), spec.torque[i]);
  }
}

}  // namespace nnsmc
