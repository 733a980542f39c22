// The joint-3 cylinder's kinematics, eq. (3)-(4) with the signed Jacobian. Twin of
// plant/hydraulics/cylinder_actuator.py (CylinderActuator.kinematics).
#pragma once

namespace nnsmc {

struct CylinderSpec {
  double d0 = 0.0, d1 = 0.0, d2 = 0.0;  // Table 1 [m]
  double q3_max = 0.0;                  // end of the one-to-one range [rad]
};
NNSMC_FIELDS(CylinderSpec, d0, d1, d2, q3_max)

}  // namespace nnsmc
