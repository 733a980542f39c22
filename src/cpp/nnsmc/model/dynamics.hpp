// The Pinocchio algorithms the kernel calls, each through the exact signature that the pin wheel's
// libpinocchio_default.so instantiates (its headers declare those instantiations `extern template`
// under PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION), so that no translation unit compiles them again.
// rnea, computeGeneralizedGravity and computeCoriolisMatrix forward any vector as an Eigen::Ref to
// their instantiation by themselves; aba and crba are instantiated for Eigen::Ref<const VectorXd>
// arguments and an explicit Convention only, so a VectorXd argument would compile them inline.
// computeJointTorqueRegressor is instantiated for VectorXd arguments, but regressor.hxx defines it
// `inline`, and GCC instantiates an inline function in sight of its definition in spite of an
// extern template declaration (about 20 s of CPU and 1.1 GB more memory, measured): so its
// declaration is repeated here, and no unit includes regressor.hpp.
// Check with `nm -C` on the objects: no pinocchio::impl::*Step* symbol may be defined there.
#pragma once

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <memory>

#include "nnsmc/api.hpp"
#include "nnsmc/model/robot_model.hpp"
#include "nnsmc/model/generated.hpp"

namespace pinocchio {

// As declared in pinocchio/algorithm/regressor.hpp (without `inline`, which does not enter the
// symbol): the definition comes from libpinocchio_default.so.
template <typename Scalar, int Options, template <typename, int> class JointCollectionTpl,
          typename ConfigVectorType, typename TangentVectorType1, typename TangentVectorType2>
typename DataTpl<Scalar, Options, JointCollectionTpl>::MatrixXs& computeJointTorqueRegressor(
    const ModelTpl<Scalar, Options, JointCollectionTpl>& model, DataTpl<Scalar, Options, JointCollectionTpl>& data,
    const Eigen::MatrixBase<ConfigVectorType>& q, const Eigen::MatrixBase<TangentVectorType1>& v,
    const Eigen::MatrixBase<TangentVectorType2>& a);

}  // namespace pinocchio

namespace nnsmc {

// The rigid-body terms of one run's model, by Pinocchio's algorithms or, when the model carries a
// generated library (RobotModel::generated), by the same algorithms generated for that model
// (codegen.cpp). The two agree to rounding (tests/test_generated_dynamics.py). Each part of a run
// owns one (its pinocchio::Data, or its generated workspace); the definitions are in model.cpp.
class NNSMC_API Dynamics {
 public:
  // On `robot`'s model, or on `model` if given: a run's own copy whose bodies change (the plant's
  // payload), announced by body_changed.
  explicit Dynamics(const RobotModel& robot, const Model* model = nullptr);
  Dynamics(const Dynamics&) = delete;
  Dynamics& operator=(const Dynamics&) = delete;

  // Body `joint`'s inertia changed in the model: its 10 parameters follow.
  void body_changed(int joint);

  // Forward dynamics qddot [rad/s^2] (aba, local convention).
  const Vector& forward(const Vector& q, const Vector& v, const Vector& tau);

  // rnea(q, w, a) - rnea_0(q, h, 0) [N m], rnea_0 on the model without gravity
  // (computed_torque.hpp's polarization).
  void computed_torque(const Vector& q, const Vector& w, const Vector& a, const Vector& h, Vector& tau);

  // M(q) [kg m^2]: the diagonal and the upper triangle are filled.
  const Matrix& mass(const Vector& q);

  // C(q, v) [N m s], Pinocchio's Coriolis matrix.
  const Matrix& coriolis(const Vector& q, const Vector& v);

  // G(q) [N m].
  const Vector& gravity(const Vector& q);

  // M^-1(q): the diagonal and the upper triangle are filled.
  const RowMatrix& minverse(const Vector& q);

  // Y(q, w, a) - Y_0(q, h, 0) [N m per dynamic parameter], Y_0 without gravity.
  const Matrix& regressor(const Vector& q, const Vector& w, const Vector& a, const Vector& h);

  bool generated() const { return generated_ != nullptr; }

 private:
  const Model& model_;
  const Model& model_no_gravity_;
  Data data_, data_no_gravity_;
  std::unique_ptr<GeneratedCall> generated_;  // null: Pinocchio's algorithms
  Vector parameters_, zero_, qddot_, g_;
  Matrix M_, C_, Y_;
  RowMatrix Minv_;
};

}  // namespace nnsmc
