// The NNSMC adaptation laws on a (5, n) weight block, rows (lambda1, lambda2, k1, k2, k3): the
// weight box and gradient descent, eq. (35)-(39), twin of controllers/adaptation.py; the
// RMS-normalized law is in learning_rate.hpp. With full_gradient the slope gradients also run
// through the feed-forward's lambda_eqv = lambda1 / lambda2 (eq. 41), given the slope feed-forward
// f_i = dtau_ff_i/dlambda_eqv_i = -(C^_ii e_i + M^_ii e'_i) (computed_torque.hpp):
//   -dE/dlambda1 += -e S f / lambda2,   -dE/dlambda2 += e S f lambda1 / lambda2^2.
// The law differentiates the network but does not own it: the bias input K_o of eq. (21) is the
// controller's (NNSMCSpec::offset_input), passed to every step.
#pragma once

#include <algorithm>
#include <cmath>

#include "learning_rate.hpp"
#include "model.hpp"

namespace nnsmc {

struct AdaptationSpec {
  bool normalized = false;
  RowMatrix lower, upper;  // the weight box, (5, n)
  bool full_gradient = false;  // gradient_path == "full": slopes also through the feed-forward
  // Gradient law: eta (5, n) and the dead zones as thresholds on e^2 (2 epsilon) [rad^2].
  RowMatrix learning_rates;
  double gain_threshold = 0.0, slope_threshold = 0.0;
  // Normalized law: the dead zones on E = e^2/2 [rad^2], max_step (5, n), beta, epsilon, and the
  // mean square at the start of the run (5, n).
  double gain_dead_zone = 0.0, slope_dead_zone = 0.0, beta = 0.0, epsilon = 0.0;
  RowMatrix max_step, mean_square;
};
NNSMC_FIELDS(AdaptationSpec, normalized, lower, upper, full_gradient, learning_rates, gain_threshold,
             slope_threshold, gain_dead_zone, slope_dead_zone, beta, epsilon, max_step, mean_square)

class Adaptation {
 public:
  explicit Adaptation(const AdaptationSpec& spec, int n)
      : spec_(spec), mean_square_(spec.mean_square), step_(5, n) {
    if (mean_square_.rows() != 5 || mean_square_.cols() != n) mean_square_ = RowMatrix::Zero(5, n);
  }

  // One step on the weights W, in place, for the network's bias input K_o; false when every
  // weight sat in its dead zone. The slope feed-forward f is read only with full_gradient.
  bool step(RowMatrix& W, const Vector& e, const Vector& edot, const Vector& sensitivity,
            double offset_input, const Vector& f) {
    const bool changed =
        spec_.normalized
            ? normalized_gradient_step(W, mean_square_, e, edot, sensitivity, offset_input,
                                       spec_.slope_dead_zone, spec_.gain_dead_zone, spec_.beta,
                                       spec_.epsilon, spec_.max_step, spec_.full_gradient, f)
            : gradient_step(W, e, edot, sensitivity, offset_input, f);
    if (changed) W = W.cwiseMax(spec_.lower).cwiseMin(spec_.upper);  // WeightBox.project
    return changed;
  }

  const RowMatrix& mean_square() const { return mean_square_; }

 private:
  // Eq. (35)-(39): w <- w - eta active(e) dE/dw, as descent_step computes it.
  bool gradient_step(RowMatrix& W, const Vector& e, const Vector& edot, const Vector& S,
                     double offset_input, const Vector& f) {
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
      double path = 0.0;
      if (spec_.full_gradient) {
        path = g * f[i];
        path /= W(1, i);
      }
      if (gated) {
        const double e2 = e[i] * e[i];
        const double slope_active = static_cast<double>(e2 > spec_.slope_threshold);
        h *= slope_active;
        path *= slope_active;
        g *= static_cast<double>(e2 > spec_.gain_threshold);
      }
      step_(0, i) = h * e[i];
      step_(1, i) = h * edot[i];
      if (spec_.full_gradient) {  // through the feed-forward's lambda_eqv, eq. (41)
        step_(0, i) -= path;
        step_(1, i) += path * (W(0, i) / W(1, i));
      }
      step_(2, i) = g * s;
      step_(3, i) = g * tanh_s;
      step_(4, i) = g * offset_input;
    }
    step_ = step_.cwiseProduct(spec_.learning_rates);
    W += step_;
    return true;
  }

  const AdaptationSpec& spec_;
  RowMatrix mean_square_, step_;
};

}  // namespace nnsmc
