// Slotine-Li adaptive computed torque with the pseudo-inertia projection of Wensing, Kim and
// Slotine (2017). Twin of controllers/slotine_li.py and controllers/pseudo_inertia.py (the projection).
#pragma once

#include <algorithm>

#include <Eigen/Eigenvalues>

#include "nnsmc/model/dynamics.hpp"
#include "nnsmc/controllers/slotine_li_spec.hpp"
#include "nnsmc/controllers/controller.hpp"

namespace nnsmc {

// Project each body's dynamic parameters onto J >= min_eigenvalue, m >= min_mass, in place
// (pseudo_inertia.project_consistent); consistent bodies are left bit-for-bit unchanged.
inline void project_consistent(Vector& p, double min_mass, double min_eigenvalue) {
  using Matrix4 = Eigen::Matrix4d;
  for (Eigen::Index b = 0; b < p.size() / 10; ++b) {
    double* x = p.data() + 10 * b;
    Eigen::Matrix3d inertia;
    inertia << x[4], x[5], x[7], x[5], x[6], x[8], x[7], x[8], x[9];
    const double trace = inertia(0, 0) + inertia(1, 1) + inertia(2, 2);
    Matrix4 J = Matrix4::Zero();
    J.topLeftCorner<3, 3>() = (0.5 * trace) * Eigen::Matrix3d::Identity() - inertia;
    J(0, 3) = J(3, 0) = x[1];
    J(1, 3) = J(3, 1) = x[2];
    J(2, 3) = J(3, 2) = x[3];
    J(3, 3) = x[0];
    Eigen::SelfAdjointEigenSolver<Matrix4> solver(J);
    const Eigen::Vector4d& eigenvalues = solver.eigenvalues();  // ascending
    if (!(eigenvalues[0] < min_eigenvalue || x[0] < min_mass)) continue;
    const Matrix4& V = solver.eigenvectors();
    Matrix4 projected = V * eigenvalues.cwiseMax(min_eigenvalue).asDiagonal() * V.transpose();
    projected(3, 3) = std::max(projected(3, 3), min_mass);
    const Eigen::Matrix3d sigma =
        0.5 * (projected.topLeftCorner<3, 3>() + projected.topLeftCorner<3, 3>().transpose());
    const Eigen::Matrix3d I = sigma.trace() * Eigen::Matrix3d::Identity() - sigma;
    x[0] = projected(3, 3);
    for (int k = 0; k < 3; ++k) x[1 + k] = 0.5 * (projected(k, 3) + projected(3, k));
    x[4] = I(0, 0), x[5] = I(0, 1), x[6] = I(1, 1), x[7] = I(0, 2), x[8] = I(1, 2), x[9] = I(2, 2);
  }
}

class SlotineLi final : public Controller {
 public:
  bool torque_jumps() const override { return true; }  // the parameter estimate steps
  SlotineLi(const SlotineLiSpec& spec, ModelHandle nominal)
      : spec_(spec),
        robot_(std::move(nominal)),
        dynamics_(*robot_),
        theta_(spec.parameters),
        n_(robot_->nv()),
        s_(n_), edot_(n_), a_(n_), half_(n_), velocity_(n_),
        Y_(n_, theta_.size()), gradient_(theta_.size()) {}

  void torque(double, const Vector& q, const Vector& v, const ReferenceSample& ref,
              Vector& tau) override {
    regressor(q, v, ref);
    tau.noalias() = Y_ * theta_;
    tau -= spec_.damping.cwiseProduct(s_);
  }

  void update(double, const Vector& q, const Vector& v, const ReferenceSample& ref,
              const Vector&) override {
    regressor(q, v, ref);
    gradient_.noalias() = Y_.transpose() * s_;  // Y^T s
    theta_ -= (spec_.dt * spec_.adaptation_gain).cwiseProduct(gradient_);
    project_consistent(theta_, spec_.min_mass, spec_.min_eigenvalue);
  }

  int gain_width() const override { return spec_.log_masses ? n_ : 0; }
  void log_gains(double* row) const override {
    for (int j = 0; j < n_; ++j) row[j] = theta_[10 * j];
  }
  SlotineLiState final_state() const { return {theta_}; }
  void restore(const SlotineLiState& state) {
    check_restored("SlotineLiState.parameters", state.parameters, theta_.size(), 1);
    for (Eigen::Index b = 0; b < theta_.size() / 10; ++b)  // each body's mass >= min_mass
      check_restored_within("SlotineLiState.parameters", 10 * b, 0, state.parameters[10 * b], spec_.min_mass,
                            std::numeric_limits<double>::infinity());
    theta_ = state.parameters;
  }

 private:
  void regressor(const Vector& q, const Vector& v, const ReferenceSample& ref) {
    slope_surface(spec_.slope, q, v, ref, s_, edot_);
    a_ = ref.a - spec_.slope.cwiseProduct(edot_);  // a_r
    half_.noalias() = 0.5 * s_;
    velocity_.noalias() = v - half_;
    Y_ = dynamics_.regressor(q, velocity_, a_, half_);
  }

  const SlotineLiSpec& spec_;
  ModelHandle robot_;
  Dynamics dynamics_;
  Vector theta_;
  int n_;
  Vector s_, edot_, a_, half_, velocity_;
  Matrix Y_;
  Vector gradient_;
};

}  // namespace nnsmc
