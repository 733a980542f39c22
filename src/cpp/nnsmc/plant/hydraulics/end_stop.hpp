// End stops of the actuators' travel: a stiff, damped contact that pushes and never pulls. Twin of
// plant/hydraulics/end_stop.py.
#pragma once

#include <algorithm>

namespace nnsmc {

// end_stop_force: the Kelvin-Voigt contact past a stop [N or N m], zero inside [low, high].
inline double end_stop_force(double y, double ydot, double low, double high, double stiffness, double damping) {
  if (y < low) return std::max(stiffness * (low - y) - damping * ydot, 0.0);
  if (y > high) return std::min(stiffness * (high - y) - damping * ydot, 0.0);
  return 0.0;
}

}  // namespace nnsmc
