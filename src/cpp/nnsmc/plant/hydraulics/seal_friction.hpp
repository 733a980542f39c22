// Seal friction of the actuators: Stribeck, pressure dependent, with a tanh-smoothed sign. Twin of
// plant/hydraulics/seal_friction.py, where the model and its sources are.
#pragma once

#include <algorithm>
#include <cmath>

#include "nnsmc/plant/hydraulics/seal_friction_spec.hpp"

namespace nnsmc {

// seal_friction_force: F_seal [N or N m] of actuator i moving at ydot with chamber pressures p_a, p_b.
inline double seal_friction_force(const SealFrictionArrays& s, int i, double ydot, double p_a, double p_b) {
  const double normal = s.coulomb[i] + s.pressure_coefficient[i] * std::max(p_a + p_b, 0.0);
  const double ratio = ydot / s.stribeck_velocity[i];
  const double stribeck = (s.breakaway[i] - s.coulomb[i]) * std::exp(-(ratio * ratio));
  return std::tanh(ydot / s.smoothing_velocity[i]) * (normal + stribeck) + s.viscous[i] * ydot;
}

}  // namespace nnsmc
