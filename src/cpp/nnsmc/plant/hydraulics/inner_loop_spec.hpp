// The run specification's structs of the inner torque loop, with their field lists: declarations only, read
// by the binding layer and the loop. The implementation is nnsmc/plant/hydraulics/inner_loop.hpp.
#pragma once

#include "nnsmc/fields.hpp"

namespace nnsmc {

// The closed set of the modes, named as inner_loop.InnerLoopMode's members (the copier matches them
// by name): the torque loop, the direct mode, the valve mode.
enum class InnerLoopMode : int { TORQUE = 0, DIRECT = 1, VALVE = 2 };

struct InnerLoopSpec {
  InnerLoopMode mode = InnerLoopMode::TORQUE;
  double force_bandwidth = 0.0;   // omega_f [rad/s] of the torque loop
  bool flow_feedforward = false;  // the valve mode's flow-linearizing feed-forward
  double rate = 0.0;              // the torque loop's sampling rate [Hz]; 0: continuous
  double pressure_noise = 0.0;    // the sampled loop's sensors' noise, std [Pa]
  double integral_time = 0.0;     // its PI's T_i [s]; 0: none
  int noise_seed = 0;             // sensor_noise's seed
};
NNSMC_FIELDS(InnerLoopSpec, mode, force_bandwidth, flow_feedforward, rate, pressure_noise, integral_time, noise_seed)

}  // namespace nnsmc
