// SMC with an adaptive switching gain (Huang, Kuo & Chang 2008; band of Plestan et al. 2010):
//   tau = C^ q_s' + G^ + M^ q_s'' - alpha tanh(s / phi) - K s,
//   alpha <- clip(alpha + dt gamma |s| (outside the band, or sign(|s| - eps) with decrease), min, max).
// Twin of controllers/adaptive_smc.py.
#pragma once

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

class AdaptiveSMC;

struct AdaptiveSMCSpec {
  using Law = AdaptiveSMC;
  Vector slope, robust_gain, switching_gain;  // lambda, K, the initial alpha
  Vector adaptation_rate, dead_zone, boundary_layer, min_switching_gain, max_switching_gain;
  bool decrease = false;
  double dt = 0.0;  // the adaptation step [s]
};
NNSMC_FIELDS(AdaptiveSMCSpec, slope, robust_gain, switching_gain, adaptation_rate, dead_zone, boundary_layer,
             min_switching_gain, max_switching_gain, decrease, dt)

// The adapted state after a run (AdaptiveSlidingModeController.switching_gain).
struct AdaptiveSMCState {
  Vector switching_gain;  // alpha [N m]
};
NNSMC_FIELDS(AdaptiveSMCState, switching_gain)

}  // namespace nnsmc
