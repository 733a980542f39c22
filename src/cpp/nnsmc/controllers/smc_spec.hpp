// The run specification's structs of sliding mode control, eq. (8)-(14), with their field lists:
// declarations only, read by the binding layer and the loop. The implementation is
// nnsmc/controllers/smc.hpp.
#pragma once

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

class SMC;

struct SMCSpec {
  using Law = SMC;
  Vector slope, robust_gain, switching_gain;  // lambda [1/s], K [N m s/rad], alpha [N m]
};
NNSMC_FIELDS(SMCSpec, slope, robust_gain, switching_gain)

}  // namespace nnsmc
