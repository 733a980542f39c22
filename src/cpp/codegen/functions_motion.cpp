// The generator's forward dynamics, computed torque, mass matrix and gravity (see codegen.cpp).
#include "codegen/symbolic.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace nnsmc::codegen {

Symbols::Symbols(const ArmModel& model)
    : q(SX::sym("q", model.nq)), v(SX::sym("v", model.nv)), a(SX::sym("a", model.nv)), h(SX::sym("h", model.nv)),
      pi(SX::sym("pi", 10 * (model.njoints - 1))), with_gravity(model.cast<SX>()), qs(entries(q)), vs(entries(v)),
      as(entries(a)), hs(entries(h)), zero(SymbolicVector::Zero(model.nv)) {
  const SymbolicVector parameters = entries(pi);
  for (int j = 1; j < model.njoints; ++j)
    with_gravity.inertias[j] = pinocchio::InertiaTpl<SX>::FromDynamicParameters(parameters.segment(10 * (j - 1), 10));
  without_gravity = with_gravity;
  without_gravity.gravity.setZero();
}

void add_motion_functions(const Symbols& s, std::vector<casadi::Function>& out) {
  SymbolicData data(s.with_gravity), data_0(s.without_gravity);
  const SymbolicVector qddot = pinocchio::aba(s.with_gravity, data, s.qs, s.vs, s.as, pinocchio::Convention::LOCAL);
  out.emplace_back("forward", std::vector<SX>{s.q, s.v, s.a, s.pi}, std::vector<SX>{expression(qddot)});
  const SymbolicVector tau = pinocchio::rnea(s.with_gravity, data, s.qs, s.vs, s.as);
  const SymbolicVector tau_0 = pinocchio::rnea(s.without_gravity, data_0, s.qs, s.hs, s.zero);
  out.emplace_back("computed_torque", std::vector<SX>{s.q, s.v, s.a, s.h, s.pi},
                   std::vector<SX>{expression(SymbolicVector(tau - tau_0))});
  pinocchio::crba(s.with_gravity, data, s.qs, pinocchio::Convention::LOCAL);
  out.emplace_back("mass", std::vector<SX>{s.q, s.pi}, std::vector<SX>{expression(symmetric(data.M))});
  const SymbolicVector gravity = pinocchio::computeGeneralizedGravity(s.with_gravity, data, s.qs);
  out.emplace_back("gravity", std::vector<SX>{s.q, s.pi}, std::vector<SX>{expression(gravity)});
}

}  // namespace nnsmc::codegen
