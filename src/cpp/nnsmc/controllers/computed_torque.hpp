// M^(q) a + C^(q, v) w + G^(q) by two RNEA calls, eq. (14). Twin of controllers/computed_torque.py:
//   M a + C(q, v) w + G = rnea(q, v - d/2, a) - rnea_0(q, d/2, 0),  d = v - w,
// with rnea_0 on the model without gravity (polarization of the quadratic form C(q, x) x).
#pragma once

#include "../model.hpp"
#include "../model/dynamics.hpp"

namespace nnsmc {

class ComputedTorque {
 public:
  explicit ComputedTorque(ModelHandle robot)
      : robot_(std::move(robot)),
        data_(robot_->model),
        data_no_gravity_(robot_->model_no_gravity),
        half_(robot_->nv()),
        velocity_(robot_->nv()),
        zero_(Vector::Zero(robot_->nv())) {}

  // M(q) a + C(q, v) (v - d) + G(q) [N m], given d = v - w.
  void with_difference(const Vector& q, const Vector& v, const Vector& d, const Vector& a, Vector& tau) {
    half_.noalias() = 0.5 * d;
    velocity_.noalias() = v - half_;
    tau = pinocchio::rnea(robot_->model, data_, q, velocity_, a);
    tau -= pinocchio::rnea(robot_->model_no_gravity, data_no_gravity_, q, half_, zero_);
  }

  // f_i = dtau_i/dlambda_i = -(C^_ii(q, v) e_i + M^_ii(q) e'_i) [N m s]: the NNSMC's slope
  // feed-forward (full gradient). crba fills the upper triangle only; the diagonal is all we read.
  void slope_feedforward(const Vector& q, const Vector& v, const Vector& e, const Vector& edot,
                         Vector& f) {
    dynamics::crba(robot_->model, data_, q);
    f = data_.M.diagonal().cwiseProduct(edot);
    pinocchio::computeCoriolisMatrix(robot_->model, data_, q, v);
    for (Eigen::Index i = 0; i < f.size(); ++i) f[i] = -(data_.C(i, i) * e[i] + f[i]);
  }

  // G^(q) [N m].
  void gravity(const Vector& q, Vector& tau) {
    tau = pinocchio::computeGeneralizedGravity(robot_->model, data_, q);
  }

  const RobotModel& robot() const { return *robot_; }

 private:
  ModelHandle robot_;
  Data data_, data_no_gravity_;
  Vector half_, velocity_, zero_;
};

}  // namespace nnsmc
