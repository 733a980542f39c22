// The run specification's structs of the inner torque loop, with their field lists: declarations only, read
// by the binding layer and the loop. The implementation is nnsmc/plant/hydraulics/inner_loop.hpp.
#pragma once

#include "../fields.hpp"

namespace nnsmc {

// The modes, as their index in INNER_LOOP_MODES of plant/hydraulics/parameters.py.
enum InnerLoopMode : int { kTorqueLoop = 0, kDirect = 1, kValve = 2 };

struct InnerLoopSpec {
  int mode = kTorqueLoop;         // an InnerLoopMode
  double force_bandwidth = 0.0;   // omega_f [rad/s] of the torque loop
  bool flow_feedforward = false;  // the valve mode's flow-linearizing feed-forward
};
NNSMC_FIELDS(InnerLoopSpec, mode, force_bandwidth, flow_feedforward)

}  // namespace nnsmc
