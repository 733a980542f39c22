// From a joint-torque command to a valve command: the torque loop with load-velocity compensation
// and the direct mode (static flow inverse). Twin of plant/hydraulics/inner_loop.py, where the
// derivation is.
#pragma once

#include "../fields.hpp"

namespace nnsmc {

struct InnerLoopSpec {
  bool direct = false;           // mode "direct", else "torque"
  double force_bandwidth = 0.0;  // omega_f [rad/s]
};
NNSMC_FIELDS(InnerLoopSpec, direct, force_bandwidth)

}  // namespace nnsmc
