// Sliding mode control, eq. (8)-(14): tau = C^ q_s' + G^ + M^ q_s'' - alpha tanh(s) - K s.
// Twin of controllers/smc.py.
#pragma once

#include "model.hpp"

namespace nnsmc {

class SMC;

struct SMCSpec {
  using Law = SMC;
  Vector slope, robust_gain, switching_gain;  // lambda [1/s], K [N m s/rad], alpha [N m]
};
NNSMC_FIELDS(SMCSpec, slope, robust_gain, switching_gain)

}  // namespace nnsmc
