// The Pinocchio algorithms the kernel calls, each through the exact signature that the pin wheel's
// libpinocchio_default.so instantiates (its headers declare those instantiations `extern template`
// under PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION), so that no translation unit compiles them again.
// rnea, computeGeneralizedGravity and computeCoriolisMatrix forward any vector as an Eigen::Ref to
// their instantiation by themselves; aba and crba are instantiated for Eigen::Ref<const VectorXd>
// arguments and an explicit Convention only, so a VectorXd argument would compile them inline.
// computeJointTorqueRegressor is instantiated for VectorXd arguments, as slotine_li.hpp calls it.
// Check with `nm -C` on the objects: no pinocchio::impl::*Step* symbol may be defined there.
#pragma once

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "../model.hpp"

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
// so the two give the same bits.
inline const pinocchio::Data::RowMatrixXs& minverse(const Model& model, Data& data, const ConstRef& q,
                                                    const ConstRef& zero) {
  pinocchio::aba(model, data, q, zero, zero, pinocchio::Convention::WORLD);
  return pinocchio::computeMinverse(model, data);
}

}  // namespace nnsmc::dynamics
