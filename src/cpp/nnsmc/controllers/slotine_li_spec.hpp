// The run specification's structs of Slotine-Li adaptive computed torque, with their field lists:
// declarations only, read by the binding layer and the loop. The implementation is
// nnsmc/controllers/slotine_li.hpp.
#pragma once

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

class SlotineLi;

struct SlotineLiSpec {
  using Law = SlotineLi;
  Vector slope, damping, adaptation_gain;  // Lambda, K_D, Gamma (10 nb)
  Vector parameters;                       // theta at the start of the run (10 nb)
  double min_mass = 0.0, min_eigenvalue = 0.0, dt = 0.0;
  bool log_masses = false;  // one body per joint: log the estimated masses
};
NNSMC_FIELDS(SlotineLiSpec, slope, damping, adaptation_gain, parameters, min_mass, min_eigenvalue, dt, log_masses)

// The adapted state after a run (SlotineLiController.parameters).
struct SlotineLiState {
  Vector parameters;  // theta (10 nb)
};
NNSMC_FIELDS(SlotineLiState, parameters)

}  // namespace nnsmc
