// M^(q) a + C^(q, v) w + G^(q) by two RNEA calls, eq. (14). Twin of controllers/computed_torque.py:
//   M a + C(q, v) w + G = rnea(q, v - d/2, a) - rnea_0(q, d/2, 0),  d = v - w,
// with rnea_0 on the model without gravity (polarization of the quadratic form C(q, x) x).
#pragma once

#include "nnsmc/model/robot_model.hpp"
#include "nnsmc/model/dynamics.hpp"

namespace nnsmc {

class ComputedTorque {
 public:
  explicit ComputedTorque(ModelHandle robot)
      : robot_(std::move(robot)), dynamics_(*robot_), half_(robot_->nv()), velocity_(robot_->nv()) {}

  // M(q) a + C(q, v) (v - d) + G(q) [N m], given d = v - w.
  void with_difference(const Vector& q, const Vector& v, const Vector& d, const Vector& a, Vector& tau) {
    half_.noalias() = 0.5 * d;
    velocity_.noalias() = v - half_;
    dynamics_.computed_torque(q, velocity_, a, half_, tau);
  }

  // f_i = dtau_i/dlambda_i = -(C^_ii(q, v) e_i + M^_ii(q) e'_i) [N m s]: the NNSMC's slope
  // feed-forward (full gradient). Only the diagonals are read.
  void slope_feedforward(const Vector& q, const Vector& v, const Vector& e, const Vector& edot,
                         Vector& f) {
    f = dynamics_.mass(q).diagonal().cwiseProduct(edot);
    const Matrix& C = dynamics_.coriolis(q, v);
    for (Eigen::Index i = 0; i < f.size(); ++i) f[i] = -(C(i, i) * e[i] + f[i]);
  }

  // G^(q) [N m].
  void gravity(const Vector& q, Vector& tau) {
    tau = dynamics_.gravity(q);
  }

  const RobotModel& robot() const { return *robot_; }

 private:
  ModelHandle robot_;
  Dynamics dynamics_;
  Vector half_, velocity_;
};

}  // namespace nnsmc
