// The joint-3 cylinder's kinematics, eq. (3)-(4) with the signed Jacobian. Twin of
// plant/hydraulics/cylinder_actuator.py (CylinderActuator.kinematics).
#pragma once

#include <algorithm>
#include <cmath>

#include "nnsmc/plant/hydraulics/cylinder_actuator_spec.hpp"

namespace nnsmc {

// (d3, J_a3): piston position [m] and signed Jacobian [m/rad] at joint angle q3 [rad].
inline void cylinder_kinematics(const CylinderSpec& c, double q3, double& y, double& jacobian) {
  q3 = std::min(std::max(q3, 0.0), c.q3_max);
  const double length = std::sqrt(c.d1 * c.d1 + c.d2 * c.d2 + 2.0 * c.d1 * c.d2 * std::cos(q3));
  y = length - c.d0;
  jacobian = -c.d1 * c.d2 * std::sin(q3) / length;
}

}  // namespace nnsmc
