// The run specification's structs of the joint-3 cylinder's geometry, eq. (3)-(6), with their field lists:
// declarations only, read by the binding layer and the loop. The implementation is
// nnsmc/plant/hydraulics/cylinder_actuator.hpp.
#pragma once

#include "nnsmc/fields.hpp"

namespace nnsmc {

struct CylinderSpec {
  double d0 = 0.0, d1 = 0.0, d2 = 0.0;  // Table 1 [m]
  double q3_max = 0.0;                  // end of the one-to-one range [rad]
};
NNSMC_FIELDS(CylinderSpec, d0, d1, d2, q3_max)

}  // namespace nnsmc
