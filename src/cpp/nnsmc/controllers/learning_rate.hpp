// RMS-normalized, trust-region gradient steps on the NNSMC weights (RMSprop; the paper's future
// work). Twin of controllers/learning_rate.py, NormalizedGradientAdaptation.step_in_place:
//   g = -dE/dw gated by the dead zones,  r <- beta r + (1 - beta) g^2 where active,
//   w <- w + max_step clip(g / (sqrt(r) + epsilon), -1, 1),  then the box (adaptation.hpp).
// The direction g, dead zones and feed-forward path included, is descent_direction
// (adaptation.hpp).
#pragma once

#include <algorithm>
#include <cmath>

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

// The step of joint i's weights W and mean square r, in place, along its gated descent direction.
inline void normalized_step(RowMatrix& W, RowMatrix& mean_square, Eigen::Index i,
                            const double direction[5], double slope_active, double gain_active,
                            double beta, double epsilon, const RowMatrix& max_step) {
  const double active[5] = {slope_active, slope_active, gain_active, gain_active, gain_active};
  for (int r = 0; r < 5; ++r) {
    if (active[r] != 0.0)
      mean_square(r, i) = beta * mean_square(r, i) + (1.0 - beta) * direction[r] * direction[r];
    double ratio = direction[r] / (std::sqrt(mean_square(r, i)) + epsilon);
    ratio = std::min(std::max(ratio, -1.0), 1.0);
    W(r, i) += max_step(r, i) * ratio;
  }
}

}  // namespace nnsmc
