// Sliding mode control, eq. (8)-(14): tau = C^ q_s' + G^ + M^ q_s'' - alpha tanh(s) - K s.
// Twin of controllers/smc.py.
#pragma once

#include "nnsmc/controllers/smc_spec.hpp"
#include "nnsmc/controllers/computed_torque.hpp"
#include "nnsmc/controllers/controller.hpp"

namespace nnsmc {

class SMC final : public Controller {
 public:
  bool torque_jumps() const override { return false; }  // no state
  SMC(const SMCSpec& spec, ModelHandle nominal)
      : spec_(spec), dynamics_(std::move(nominal)), s_(spec.slope.size()), edot_(s_.size()), a_(s_.size()), tanh_s_(s_.size()) {}

  void torque(double, const Vector& q, const Vector& v, const ReferenceSample& ref,
              Vector& tau) override {
    slope_surface(spec_.slope, q, v, ref, s_, edot_);
    a_ = ref.a - spec_.slope.cwiseProduct(edot_);  // q_s'' = q_d'' - lambda e', eq. (13)
    dynamics_.with_difference(q, v, s_, a_, tau);  // v - q_s' = s
    tanh_into(s_, tanh_s_);
    tau -= spec_.switching_gain.cwiseProduct(tanh_s_);
    tau -= spec_.robust_gain.cwiseProduct(s_);
  }

 private:
  const SMCSpec& spec_;
  ComputedTorque dynamics_;
  Vector s_, edot_, a_, tanh_s_;
};

}  // namespace nnsmc
