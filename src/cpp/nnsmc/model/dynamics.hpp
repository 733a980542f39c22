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

#include "../model.hpp"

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

namespace nnsmc::dynamics {

using ConstRef = Eigen::Ref<const Vector>;

// Forward dynamics qddot [rad/s^2] (the local convention, pinocchio::aba's default).
inline const Vector& aba(const Model& model, Data& data, const ConstRef& q, const ConstRef& v,
                         const ConstRef& tau) {
  return pinocchio::aba(model, data, q, v, tau, pinocchio::Convention::LOCAL);
}

// M(q), upper triangle only (pinocchio::crba's default convention).
inline const Matrix& crba(const Model& model, Data& data, const ConstRef& q) {
  return pinocchio::crba(model, data, q, pinocchio::Convention::LOCAL);
}

// M^-1(q), upper triangle only. The library instantiates computeMinverse(model, data), which reads
// what aba in the world convention leaves in data (U, Dinv, J), and not computeMinverse(model, data,
// q); both run the same operations on the same inertias (velocity and torque do not enter them),
// so the two give the same bits (checked on 20,000 random states of the 3-DOF arm, UR5 and Panda).
// The full aba costs an NNSMC run 3-10 % more time; computeMinverse(q) compiled inline would cost
// this header's every includer about 60 s of CPU and 1.6 GB more memory (measured).
inline const pinocchio::Data::RowMatrixXs& minverse(const Model& model, Data& data, const ConstRef& q,
                                                    const ConstRef& zero) {
  pinocchio::aba(model, data, q, zero, zero, pinocchio::Convention::WORLD);
  return pinocchio::computeMinverse(model, data);
}

// The joint torque regressor Y(q, v, a) [N m per dynamic parameter], tau = Y theta.
inline const Matrix& joint_torque_regressor(const Model& model, Data& data, const Vector& q, const Vector& v,
                                            const Vector& a) {
  return pinocchio::computeJointTorqueRegressor<double, 0, pinocchio::JointCollectionDefaultTpl, Vector, Vector,
                                                Vector>(model, data, q, v, a);
}

}  // namespace nnsmc::dynamics
