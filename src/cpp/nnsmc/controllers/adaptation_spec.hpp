// The NNSMC adaptation laws on a (5, n) weight block, rows (lambda1, lambda2, k1, k2, k3): the
// dead zones, the descent direction of eq. (35)-(39) and the weight box, twin of
// controllers/adaptation.py; the RMS-normalized step is in learning_rate.hpp. With full_gradient
// the slope gradients also run through the feed-forward's lambda_eqv = lambda1 / lambda2 (eq. 41),
// given the slope feed-forward f_i = dtau_ff_i/dlambda_eqv_i = -(C^_ii e_i + M^_ii e'_i)
// (computed_torque.hpp):
//   -dE/dlambda1 += -e S f / lambda2,   -dE/dlambda2 += e S f lambda1 / lambda2^2.
// The law differentiates the network but does not own it: the bias input K_o of eq. (21) is the
// controller's (NNSMCSpec::offset_input), passed to every step.
#pragma once

#include <variant>

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

// The gradient law's step: eta (5, n), eq. (35)-(39) (adaptation.GradientAdaptation).
struct GradientStepSpec {
  RowMatrix learning_rates;
};
NNSMC_FIELDS(GradientStepSpec, learning_rates)

// The RMS-normalized step (learning_rate.NormalizedGradientAdaptation): max_step (5, n), beta,
// epsilon, and the mean square at the start of the run (5, n).
struct NormalizedStepSpec {
  double beta = 0.0, epsilon = 0.0;
  RowMatrix max_step, mean_square;
};
NNSMC_FIELDS(NormalizedStepSpec, beta, epsilon, max_step, mean_square)

// The closed set of the built-in laws' steps.
using AdaptationStep = std::variant<GradientStepSpec, NormalizedStepSpec>;

struct AdaptationSpec {
  RowMatrix lower, upper;  // the weight box, (5, n)
  bool full_gradient = false;  // gradient_path == "full": slopes also through the feed-forward
  // Both laws: the dead zones as thresholds on e^2 (2 epsilon) [rad^2].
  double gain_threshold = 0.0, slope_threshold = 0.0;
  AdaptationStep step;
};
NNSMC_FIELDS(AdaptationSpec, lower, upper, full_gradient, gain_threshold, slope_threshold, step)

}  // namespace nnsmc
