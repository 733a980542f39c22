// Joint-space PD, eq. (7), with and without gravity compensation. Twin of controllers/pd.py.
#pragma once

#include "nnsmc/controllers/pd_spec.hpp"
#include "nnsmc/controllers/computed_torque.hpp"
#include "nnsmc/controllers/controller.hpp"

namespace nnsmc {

class PD final : public Controller {
 public:
  bool torque_jumps() const override { return false; }  // no state
  PD(const PDSpec& spec, ModelHandle nominal) : spec_(spec), dynamics_(std::move(nominal)) {}

  void torque(double, const Vector& q, const Vector& v, const ReferenceSample& ref,
              Vector& tau) override {
    if (spec_.gravity) {
      dynamics_.gravity(q, tau);
      tau += spec_.kp.cwiseProduct(ref.q - q);
      tau += spec_.kd.cwiseProduct(ref.v - v);
    } else {
      tau = spec_.kp.cwiseProduct(ref.q - q) + spec_.kd.cwiseProduct(ref.v - v);
    }
  }

 private:
  const PDSpec& spec_;
  ComputedTorque dynamics_;
};

}  // namespace nnsmc
