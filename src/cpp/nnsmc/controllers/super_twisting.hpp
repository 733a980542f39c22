// Super-twisting sliding mode control (Levant 1993; Moreno & Osorio 2012) on eq. (14)'s structure.
// Twin of controllers/super_twisting.py; its spec is super_twisting_spec.hpp.
#pragma once

#include <cmath>

#include "nnsmc/controllers/super_twisting_spec.hpp"
#include "nnsmc/controllers/computed_torque.hpp"
#include "nnsmc/controllers/controller.hpp"

namespace nnsmc {

class SuperTwisting final : public Controller {
 public:
  bool torque_jumps() const override { return true; }  // the integral z steps
  SuperTwisting(const SuperTwistingSpec& spec, ModelHandle nominal)
      : spec_(spec),
        dynamics_(std::move(nominal)),
        z_(spec.integral_term),
        s_(z_.size()), edot_(z_.size()), a_(z_.size()) {}

  void torque(double, const Vector& q, const Vector& v, const ReferenceSample& ref,
              Vector& tau) override {
    slope_surface(spec_.slope, q, v, ref, s_, edot_);
    a_ = ref.a - spec_.slope.cwiseProduct(edot_);  // q_s'' = q_d'' - lambda e', eq. (13)
    dynamics_.with_difference(q, v, s_, a_, tau);  // v - q_s' = s
    for (Eigen::Index i = 0; i < tau.size(); ++i) {
      tau[i] -= spec_.k1[i] * std::sqrt(std::abs(s_[i])) * sign(s_[i]);
      tau[i] += z_[i];
      tau[i] -= spec_.robust_gain[i] * s_[i];
    }
  }

  void update(double, const Vector& q, const Vector& v, const ReferenceSample& ref,
              const Vector&) override {
    slope_surface(spec_.slope, q, v, ref, s_, edot_);
    for (Eigen::Index i = 0; i < z_.size(); ++i)
      z_[i] = z_[i] + spec_.dt * (-(spec_.k2[i] * sign(s_[i])));  // z' = -k2 sign(s)
  }

  int gain_width() const override { return static_cast<int>(z_.size()); }
  void log_gains(double* row) const override { Eigen::Map<Vector>(row, z_.size()) = z_; }
  SuperTwistingState final_state() const { return {z_}; }
  void restore(const SuperTwistingState& state) {
    check_restored("SuperTwistingState.integral_term", state.integral_term, z_.size(), 1);
    z_ = state.integral_term;
  }

 private:
  const SuperTwistingSpec& spec_;
  ComputedTorque dynamics_;
  Vector z_, s_, edot_, a_;
};

}  // namespace nnsmc
