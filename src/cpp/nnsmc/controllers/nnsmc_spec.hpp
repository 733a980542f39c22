// Neural-network sliding mode control, Sections 3.2-3.3. Twin of controllers/nnsmc.py:
//   tau = C^ q_s' + G^ + M^ q_s'' + u,   u = -k1 s - k2 tanh(s) - k3 K_o,   eq. (19)-(23),
//   q_s' = q_d' - lambda_eqv e,  q_s'' = q_d'' - lambda_eqv e',  lambda_eqv = lambda1 / lambda2 (41),
// with one step of the adaptation law per control period (adaptation.hpp) through the plant
// sensitivity (sensitivity.hpp).
#pragma once

#include "nnsmc/controllers/adaptation_spec.hpp"
#include "nnsmc/model/robot_model.hpp"
#include "nnsmc/controllers/sensitivity_spec.hpp"

namespace nnsmc {

class NNSMC;

struct NNSMCSpec {
  using Law = NNSMC;
  RowMatrix weights;  // (5, n) at the start of the run
  double offset_input = 1.0;  // the network's bias input K_o of eq. (21)
  AdaptationSpec adaptation;
  SensitivitySpec sensitivity;
};
NNSMC_FIELDS(NNSMCSpec, weights, offset_input, adaptation, sensitivity)

// The adapted state after a run: the weights, the normalized law's mean square and the
// finite-difference sensitivity's estimate and history (the SensitivitySpec fields of the same names).
struct NNSMCState {
  RowMatrix weights, mean_square;  // (5, n)
  Vector estimate, q_previous, tau_previous, tau_before;
  int observed = 0;
};
NNSMC_FIELDS(NNSMCState, weights, mean_square, estimate, q_previous, tau_previous, tau_before, observed)

}  // namespace nnsmc
