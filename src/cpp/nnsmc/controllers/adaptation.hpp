// The NNSMC adaptation laws on a (5, n) weight block: the dead zones, the descent direction of
// eq. (35)-(39) and the weight box. Twin of controllers/adaptation.py; its spec, with the law's derivation,
// is adaptation_spec.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <variant>

#include "nnsmc/controllers/adaptation_spec.hpp"
#include "nnsmc/controllers/learning_rate.hpp"

namespace nnsmc {

// Section 3.2's dead zones: a weight adapts while E = e^2/2 > epsilon (eq. 24), compared as
// e^2 > 2 epsilon (the spec's thresholds). AdaptationLaw.dead_zones.
inline bool outside_dead_zone(double e, double threshold) { return e * e > threshold; }

// The descent direction -dE/dw of joint i's five weights at W, eq. (35)-(39) without eta: with
// g = e S and c = -du/ds = k1 + k2 (1 - tanh^2 s), -dE/dk = g (s, tanh s, K_o) and
// -dE/dlambda = g c (e, e'), plus the feed-forward path p = g f / lambda2 with full_gradient. The
// slope rows are multiplied by slope_active and the gain rows by gain_active (1 or 0: the dead
// zones). The operations of descent_step (controllers/adaptation.py), in its order.
inline void descent_direction(const RowMatrix& W, Eigen::Index i, double e, double edot, double S,
                              double offset_input, bool full_gradient, double f,
                              double slope_active, double gain_active, double direction[5]) {
  double s = W(0, i) * e;
  s += W(1, i) * edot;  // Eq. (19)
  const double tanh_s = std::tanh(s);
  double g = e * S;
  double c = 1.0 - tanh_s * tanh_s;
  c *= W(3, i);
  c += W(2, i);
  double h = c * g;
  double path = 0.0;
  if (full_gradient) {
    path = g * f;
    path /= W(1, i);
  }
  h *= slope_active;
  path *= slope_active;
  g *= gain_active;
  direction[0] = h * e;
  direction[1] = h * edot;
  if (full_gradient) {  // through the feed-forward's lambda_eqv, eq. (41)
    direction[0] -= path;
    direction[1] += path * (W(0, i) / W(1, i));
  }
  direction[2] = g * s;
  direction[3] = g * tanh_s;
  direction[4] = g * offset_input;
}

class Adaptation {
 public:
  explicit Adaptation(const AdaptationSpec& spec, int n)
      : spec_(spec),
        gradient_(std::get_if<GradientStepSpec>(&spec.step)),
        normalized_(std::get_if<NormalizedStepSpec>(&spec.step)),
        gain_threshold_(spec.gain_threshold),
        slope_threshold_(spec.slope_threshold) {
    if (normalized_) mean_square_ = normalized_->mean_square;
    if (mean_square_.rows() != 5 || mean_square_.cols() != n) mean_square_ = RowMatrix::Zero(5, n);
  }

  // One step on the weights W, in place, for the network's bias input K_o; false when every
  // weight sat in its dead zone. The slope feed-forward f is read only with full_gradient. Both
  // laws step along descent_direction: the gradient law by eta (eq. 35-39), the normalized one by
  // its RMS-normalized trust region (learning_rate.hpp).
  bool step(RowMatrix& W, const Vector& e, const Vector& edot, const Vector& sensitivity,
            double offset_input, const Vector& f) {
    const Eigen::Index n = e.size();
    const double lowest = std::min(gain_threshold_, slope_threshold_);
    bool adapts = false;
    for (Eigen::Index i = 0; i < n; ++i) adapts = adapts || outside_dead_zone(e[i], lowest);
    if (!adapts) return false;  // every joint inside both dead zones
    for (Eigen::Index i = 0; i < n; ++i) {
      const double slope_active = outside_dead_zone(e[i], slope_threshold_);
      const double gain_active = outside_dead_zone(e[i], gain_threshold_);
      double direction[5];
      descent_direction(W, i, e[i], edot[i], sensitivity[i], offset_input, spec_.full_gradient,
                        spec_.full_gradient ? f[i] : 0.0, slope_active, gain_active, direction);
      if (normalized_) {
        normalized_step(W, mean_square_, i, direction, slope_active, gain_active, normalized_->beta,
                        normalized_->epsilon, normalized_->max_step);
      } else {
        for (int r = 0; r < 5; ++r) W(r, i) += direction[r] * gradient_->learning_rates(r, i);
      }
    }
    W = W.cwiseMax(spec_.lower).cwiseMin(spec_.upper);  // WeightBox.project
    return true;
  }

  const RowMatrix& mean_square() const { return mean_square_; }
  void restore(const RowMatrix& mean_square) { mean_square_ = mean_square; }  // shape checked by the law

 private:
  const AdaptationSpec& spec_;
  const GradientStepSpec* gradient_;  // one of the two is set: the law's step
  const NormalizedStepSpec* normalized_;
  double gain_threshold_, slope_threshold_;  // [rad^2], on e^2
  RowMatrix mean_square_;
};

}  // namespace nnsmc
