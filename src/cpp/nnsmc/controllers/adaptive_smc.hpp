// SMC with an adaptive switching gain (Huang, Kuo & Chang 2008; band of Plestan et al. 2010).
// Twin of controllers/adaptive_smc.py; its spec is adaptive_smc_spec.hpp.
#pragma once

#include <algorithm>
#include <cmath>

#include "nnsmc/controllers/adaptive_smc_spec.hpp"
#include "nnsmc/controllers/computed_torque.hpp"
#include "nnsmc/controllers/controller.hpp"

namespace nnsmc {

class AdaptiveSMC final : public Controller {
 public:
  bool torque_jumps() const override { return true; }  // the switching gain steps
  AdaptiveSMC(const AdaptiveSMCSpec& spec, ModelHandle nominal)
      : spec_(spec),
        dynamics_(std::move(nominal)),
        alpha_(spec.switching_gain),
        s_(alpha_.size()), edot_(alpha_.size()), a_(alpha_.size()) {}

  void torque(double, const Vector& q, const Vector& v, const ReferenceSample& ref,
              Vector& tau) override {
    slope_surface(spec_.slope, q, v, ref, s_, edot_);
    a_ = ref.a - spec_.slope.cwiseProduct(edot_);
    dynamics_.with_difference(q, v, s_, a_, tau);
    for (Eigen::Index i = 0; i < tau.size(); ++i) {
      tau[i] -= alpha_[i] * std::tanh(s_[i] / spec_.boundary_layer[i]);
      tau[i] -= spec_.robust_gain[i] * s_[i];
    }
  }

  void update(double, const Vector& q, const Vector& v, const ReferenceSample& ref,
              const Vector&) override {
    slope_surface(spec_.slope, q, v, ref, s_, edot_);
    for (Eigen::Index i = 0; i < s_.size(); ++i) {
      const double magnitude = std::abs(s_[i]);
      const bool outside = magnitude > spec_.dead_zone[i];
      const double rate = spec_.decrease
                              ? spec_.adaptation_rate[i] * magnitude * (outside ? 1.0 : -1.0)
                              : spec_.adaptation_rate[i] * magnitude * static_cast<double>(outside);
      alpha_[i] = std::min(std::max(alpha_[i] + spec_.dt * rate, spec_.min_switching_gain[i]),
                           spec_.max_switching_gain[i]);
    }
  }

  int gain_width() const override { return static_cast<int>(alpha_.size()); }
  void log_gains(double* row) const override { Eigen::Map<Vector>(row, alpha_.size()) = alpha_; }
  AdaptiveSMCState final_state() const { return {alpha_}; }
  void restore(const AdaptiveSMCState& state) {
    check_restored("AdaptiveSMCState.switching_gain", state.switching_gain, alpha_.size(), 1);
    for (Eigen::Index i = 0; i < alpha_.size(); ++i)
      check_restored_within("AdaptiveSMCState.switching_gain", i, 0, state.switching_gain[i],
                            spec_.min_switching_gain[i], spec_.max_switching_gain[i]);
    alpha_ = state.switching_gain;
  }

 private:
  const AdaptiveSMCSpec& spec_;
  ComputedTorque dynamics_;
  Vector alpha_, s_, edot_, a_;
};

}  // namespace nnsmc
