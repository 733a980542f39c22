// The robot model's rigid-body terms by Pinocchio's algorithms or by its generated library
// (model/dynamics.hpp); the model's text and the library's loading are in model.cpp.
#include "nnsmc/model/dynamics.hpp"

namespace nnsmc {

namespace {

using ConstRef = Eigen::Ref<const Vector>;

}  // namespace

Dynamics::Dynamics(const RobotModel& robot, const Model* model)
    : model_(model ? *model : robot.model),
      model_no_gravity_(robot.model_no_gravity),
      data_(model_),
      data_no_gravity_(model_no_gravity_),
      parameters_(robot.parameters),
      zero_(Vector::Zero(robot.nv())) {
  if (robot.generated) {
    generated_ = std::make_unique<GeneratedCall>(robot.generated);
    const int n = robot.nv();
    qddot_.resize(n);
    g_.resize(n);
    M_.resize(n, n);
    C_.resize(n, n);
    Minv_.resize(n, n);
    Y_.resize(n, parameters_.size());
  }
}

void Dynamics::body_changed(int joint) {
  parameters_.segment<10>(10 * (joint - 1)) = model_.inertias[joint].toDynamicParameters();
}

const Vector& Dynamics::forward(const Vector& q, const Vector& v, const Vector& tau) {
  if (!generated_) return pinocchio::aba(model_, data_, ConstRef(q), ConstRef(v), ConstRef(tau), pinocchio::Convention::LOCAL);
  (*generated_)(GeneratedLibrary::FORWARD, {q.data(), v.data(), tau.data(), parameters_.data()}, qddot_.data());
  return qddot_;
}

void Dynamics::computed_torque(const Vector& q, const Vector& w, const Vector& a, const Vector& h, Vector& tau) {
  if (!generated_) {
    tau = pinocchio::rnea(model_, data_, q, w, a);
    tau -= pinocchio::rnea(model_no_gravity_, data_no_gravity_, q, h, zero_);
    return;
  }
  tau.resize(q.size());
  (*generated_)(GeneratedLibrary::COMPUTED_TORQUE, {q.data(), w.data(), a.data(), h.data(), parameters_.data()},
                tau.data());
}

const Matrix& Dynamics::mass(const Vector& q) {
  if (!generated_) return pinocchio::crba(model_, data_, ConstRef(q), pinocchio::Convention::LOCAL);
  (*generated_)(GeneratedLibrary::MASS, {q.data(), parameters_.data()}, M_.data());
  return M_;
}

const Matrix& Dynamics::coriolis(const Vector& q, const Vector& v) {
  if (!generated_) return pinocchio::computeCoriolisMatrix(model_, data_, q, v);
  (*generated_)(GeneratedLibrary::CORIOLIS, {q.data(), v.data(), parameters_.data()}, C_.data());
  return C_;
}

const Vector& Dynamics::gravity(const Vector& q) {
  if (!generated_) return pinocchio::computeGeneralizedGravity(model_, data_, q);
  (*generated_)(GeneratedLibrary::GRAVITY, {q.data(), parameters_.data()}, g_.data());
  return g_;
}

// The library instantiates computeMinverse(model, data), which reads what aba in the world
// convention leaves in data (U, Dinv, J), and not computeMinverse(model, data, q); both run the
// same operations on the same inertias (velocity and torque do not enter them), so the two give
// the same bits (checked on 20,000 random states of the 3-DOF arm, UR5 and Panda).
const RowMatrix& Dynamics::minverse(const Vector& q) {
  if (!generated_) {
    pinocchio::aba(model_, data_, ConstRef(q), ConstRef(zero_), ConstRef(zero_), pinocchio::Convention::WORLD);
    return pinocchio::computeMinverse(model_, data_);
  }
  // CasADi writes column-major: M^-1 is symmetric, so its rows are its columns.
  (*generated_)(GeneratedLibrary::MINVERSE, {q.data(), parameters_.data()}, Minv_.data());
  return Minv_;
}

const Matrix& Dynamics::regressor(const Vector& q, const Vector& w, const Vector& a, const Vector& h) {
  if (!generated_) {
    Y_ = pinocchio::computeJointTorqueRegressor<double, 0, pinocchio::JointCollectionDefaultTpl, Vector, Vector, Vector>(
        model_, data_, q, w, a);
    Y_ -= pinocchio::computeJointTorqueRegressor<double, 0, pinocchio::JointCollectionDefaultTpl, Vector, Vector,
                                                 Vector>(model_no_gravity_, data_no_gravity_, q, h, zero_);
    return Y_;
  }
  (*generated_)(GeneratedLibrary::REGRESSOR, {q.data(), w.data(), a.data(), h.data()}, Y_.data());
  return Y_;
}

}  // namespace nnsmc
