// RMS-normalized, trust-region gradient steps on the NNSMC weights (RMSprop; the paper's future
// work). Twin of controllers/learning_rate.py, NormalizedGradientAdaptation.step_in_place:
//   g = -dE/dw gated by the dead zones,  r <- beta r + (1 - beta) g^2 where active,
//   w <- w + max_step clip(g / (sqrt(r) + epsilon), -1, 1),  then the box (adaptation.hpp).
// With full_gradient, g of the slopes includes the feed-forward path (adaptation.hpp).
#pragma once

#include <algorithm>
#include <cmath>

#include "model.hpp"

namespace nnsmc {

// One step on W and the mean square r, in place; false when every weight sat in its dead zone.
inline bool normalized_gradient_step(RowMatrix& W, RowMatrix& mean_square, const Vector& e,
                                     const Vector& edot, const Vector& S, double offset_input,
                                     double slope_dead_zone, double gain_dead_zone, double beta,
                                     double epsilon, const RowMatrix& max_step,
                                     bool full_gradient, const Vector& f) {
  const Eigen::Index n = e.size();
  bool any = false;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double cost = 0.5 * e[i] * e[i];  // Eq. (24)
    any = any || cost > slope_dead_zone || cost > gain_dead_zone;
  }
  if (!any) return false;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double cost = 0.5 * e[i] * e[i];
    const double slope_active = cost > slope_dead_zone;
    const double gain_active = cost > gain_dead_zone;
    const double s = W(0, i) * e[i] + W(1, i) * edot[i];
    const double tanh_s = std::tanh(s);
    const double du_ds = -(W(2, i) + W(3, i) * (1.0 - tanh_s * tanh_s));  // Eq. (33)-(34)
    const double factor = e[i] * S[i];
    double gradient[5] = {du_ds * e[i], du_ds * edot[i], -s, -tanh_s, -offset_input};
    if (full_gradient) {  // the feed-forward path, as AdaptationLaw.gradient
      const double dtau_dlambda1 = f[i] / W(1, i);
      gradient[0] += dtau_dlambda1;
      gradient[1] -= dtau_dlambda1 * (W(0, i) / W(1, i));
    }
    const double active[5] = {slope_active, slope_active, gain_active, gain_active, gain_active};
    for (int r = 0; r < 5; ++r) {
      double direction = -(gradient[r] * factor);
      direction *= active[r];
      if (active[r] != 0.0)
        mean_square(r, i) = beta * mean_square(r, i) + (1.0 - beta) * direction * direction;
      double ratio = direction / (std::sqrt(mean_square(r, i)) + epsilon);
      ratio = std::min(std::max(ratio, -1.0), 1.0);
      W(r, i) += max_step(r, i) * ratio;
    }
  }
  return true;
}

}  // namespace nnsmc
