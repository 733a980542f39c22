// Super-twisting sliding mode control (Levant 1993; Moreno & Osorio 2012) on eq. (14)'s structure:
//   tau = C^ q_s' + G^ + M^ q_s'' - k1 |s|^(1/2) sign(s) + z - K s,   z <- z + dt (-k2 sign(s)).
// Twin of controllers/super_twisting.py: the same operations in the same order.
#pragma once

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

class SuperTwisting;

struct SuperTwistingSpec {
  using Law = SuperTwisting;
  Vector slope, robust_gain;  // lambda [1/s], K [N m s/rad] (0: Levant's plain law)
  Vector k1, k2;              // [N m/(rad/s)^(1/2)], [N m/s]
  Vector integral_term;       // z at the start of the run [N m]
  double dt = 0.0;            // the step of z [s]
};
NNSMC_FIELDS(SuperTwistingSpec, slope, robust_gain, k1, k2, integral_term, dt)

// The adapted state after a run (SuperTwistingController.integral_term).
struct SuperTwistingState {
  Vector integral_term;  // z [N m]
};
NNSMC_FIELDS(SuperTwistingState, integral_term)

}  // namespace nnsmc
