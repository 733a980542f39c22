// The run specification's structs of the actuator limits, with their field lists: declarations only, read
// by the binding layer and the loop. The implementation is nnsmc/plant/actuators.hpp.
#pragma once

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

struct ActuatorSpec {
  Vector torque;     // largest |tau_i| [N m], inf for none
  Vector rate;       // largest |dtau_i/dt| [N m/s]; empty for no rate limit
  bool limited = false;  // any limit can act (ActuatorLimits.limited)
};
NNSMC_FIELDS(ActuatorSpec, torque, rate, limited)

}  // namespace nnsmc
