// The run specification's structs of the inner torque loop, with their field lists: declarations only, read
// by the binding layer and the loop. The implementation is nnsmc/plant/hydraulics/inner_loop.hpp.
#pragma once

#include "../fields.hpp"

namespace nnsmc {

struct InnerLoopSpec {
  bool direct = false;           // mode "direct", else "torque"
  double force_bandwidth = 0.0;  // omega_f [rad/s]
};
NNSMC_FIELDS(InnerLoopSpec, direct, force_bandwidth)

}  // namespace nnsmc
