// The NNSMC adaptation laws on a (5, n) weight block, rows (lambda1, lambda2, k1, k2, k3).
// Twin of controllers/adaptation.py (gradient descent, eq. 35-39) and
// controllers/learning_rate.py (RMS-normalized trust-region steps).
#pragma once

#include <algorithm>
#include <cmath>

#include "model.hpp"

namespace nnsmc {

struct AdaptationSpec {
  bool normalized = false;
  RowMatrix lower, upper;  // the weight box, (5, n)
  double offset_input = 1.0;  // K_o of eq. (21)
  // Gradient law: eta (5, n) and the dead zones as thresholds on e^2 (2 epsilon) [rad^2].
  RowMatrix learning_rates;
  double gain_threshold = 0.0, slope_threshold = 0.0;
  // Normalized law: the dead zones on E = e^2/2 [rad^2], max_step (5, n), beta, epsilon, and the
  // mean square at the start of the run (5, n).
  double gain_dead_zone = 0.0, slope_dead_zone = 0.0, beta = 0.0, epsilon = 0.0;
  RowMatrix max_step, mean_square;
};

class Adaptation {
 public:
  explicit Adaptation(const AdaptationSpec& spec, int n)
      : spec_(spec), mean_square_(spec.mean_square), step_(5, n) {
    if (mean_square_.rows() != 5 || mean_square_.cols() != n) mean_square_ = RowMatrix::Zero(5, n);
  }

  // One step on the weights W, in place; false when every weight sat in its dead zone.
  bool step(RowMatrix& W, const Vector& e, const Vector& edot, const Vector& sensitivity) {
    const bool changed = spec_.normalized ? normalized_step(W, e, edot, sensitivity)
                                          : gradient_step(W, e, edot, sensitivity);
    if (changed) W = W.cwiseMax(spec_.lower).cwiseMin(spec_.upper);  // WeightBox.project
    return changed;
  }

  const RowMatrix& mean_square() const { return mean_square_; }

 private:
  // Eq. (35)-(39): w <- w - eta active(e) dE/dw, as descent_step computes it.
  bool gradient_step(RowMatrix& W, const Vector& e, const Vector& edot, const Vector& S) {
    const Eigen::Index n = e.size();
    const double lowest = std::min(spec_.gain_threshold, spec_.slope_threshold);
    const double highest = std::max(spec_.gain_threshold, spec_.slope_threshold);
    double largest = -INFINITY, smallest = INFINITY;
    for (Eigen::Index i = 0; i < n; ++i) {
      largest = std::max(largest, e[i] * e[i]);
      smallest = std::min(smallest, e[i] * e[i]);
    }
    if (largest <= lowest) return false;  // every joint inside both dead zones
    const bool gated = smallest <= highest;
    for (Eigen::Index i = 0; i < n; ++i) {
      double s = W(0, i) * e[i];
      s += W(1, i) * edot[i];  // Eq. (19)
      const double tanh_s = std::tanh(s);
      double g = e[i] * S[i];
      double c = 1.0 - tanh_s * tanh_s;
      c *= W(3, i);
      c += W(2, i);
      double h = c * g;
      if (gated) {
        const double e2 = e[i] * e[i];
        h *= static_cast<double>(e2 > spec_.slope_threshold);
        g *= static_cast<double>(e2 > spec_.gain_threshold);
      }
      step_(0, i) = h * e[i];
      step_(1, i) = h * edot[i];
      step_(2, i) = g * s;
      step_(3, i) = g * tanh_s;
      step_(4, i) = g * spec_.offset_input;
    }
    step_ = step_.cwiseProduct(spec_.learning_rates);
    W += step_;
    return true;
  }

  // RMSprop with a trust region, learning_rate.NormalizedGradientAdaptation.step_in_place.
  bool normalized_step(RowMatrix& W, const Vector& e, const Vector& edot, const Vector& S) {
    const Eigen::Index n = e.size();
    bool any = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double cost = 0.5 * e[i] * e[i];  // Eq. (24)
      any = any || cost > spec_.slope_dead_zone || cost > spec_.gain_dead_zone;
    }
    if (!any) return false;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double cost = 0.5 * e[i] * e[i];
      const double slope_active = cost > spec_.slope_dead_zone;
      const double gain_active = cost > spec_.gain_dead_zone;
      const double s = W(0, i) * e[i] + W(1, i) * edot[i];
      const double tanh_s = std::tanh(s);
      const double du_ds = -(W(2, i) + W(3, i) * (1.0 - tanh_s * tanh_s));  // Eq. (33)-(34)
      const double factor = e[i] * S[i];
      const double gradient[5] = {du_ds * e[i], du_ds * edot[i], -s, -tanh_s, -spec_.offset_input};
      const double active[5] = {slope_active, slope_active, gain_active, gain_active, gain_active};
      for (int r = 0; r < 5; ++r) {
        double direction = -(gradient[r] * factor);
        direction *= active[r];
        if (active[r] != 0.0)
          mean_square_(r, i) =
              spec_.beta * mean_square_(r, i) + (1.0 - spec_.beta) * direction * direction;
        double ratio = direction / (std::sqrt(mean_square_(r, i)) + spec_.epsilon);
        ratio = std::min(std::max(ratio, -1.0), 1.0);
        W(r, i) += spec_.max_step(r, i) * ratio;
      }
    }
    return true;
  }

  const AdaptationSpec& spec_;
  RowMatrix mean_square_, step_;
};

}  // namespace nnsmc
