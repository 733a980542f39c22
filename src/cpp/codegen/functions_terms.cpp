// The generator's Coriolis matrix, inverse mass matrix and regressor (see codegen.cpp).
#include "codegen/symbolic.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace nnsmc::codegen {

void add_term_functions(const Symbols& s, std::vector<casadi::Function>& out) {
  SymbolicData data(s.with_gravity), data_0(s.without_gravity);
  pinocchio::computeCoriolisMatrix(s.with_gravity, data, s.qs, s.vs);
  out.emplace_back("coriolis", std::vector<SX>{s.q, s.v, s.pi}, std::vector<SX>{expression(data.C)});
  pinocchio::computeMinverse(s.with_gravity, data, s.qs);
  out.emplace_back("minverse", std::vector<SX>{s.q, s.pi}, std::vector<SX>{expression(symmetric(data.Minv))});
  const SymbolicMatrix Y = pinocchio::computeJointTorqueRegressor(s.with_gravity, data, s.qs, s.vs, s.as);
  const SymbolicMatrix Y_0 = pinocchio::computeJointTorqueRegressor(s.without_gravity, data_0, s.qs, s.hs, s.zero);
  out.emplace_back("regressor", std::vector<SX>{s.q, s.v, s.a, s.h},
                   std::vector<SX>{expression(SymbolicMatrix(Y - Y_0))});
}

}  // namespace nnsmc::codegen
