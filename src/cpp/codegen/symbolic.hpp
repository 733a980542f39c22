// The symbolic model of the generator (codegen.cpp): one model on casadi::SX with its bodies'
// inertial parameters as symbols, in the arm joint collection (joint_collection.hpp), and the
// helpers between Eigen and CasADi. The algorithms are split over units (functions_*.cpp), which
// compile in parallel: their templates on casadi::SX cost the most of the package's build.
#pragma once

#include <pinocchio/autodiff/casadi.hpp>  // first: Pinocchio's traits for casadi::SX

#include <casadi/casadi.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <vector>

#include "codegen/joint_collection.hpp"

namespace nnsmc::codegen {

using SX = casadi::SX;
using SymbolicModel = pinocchio::ModelTpl<SX, 0, ArmJointCollectionTpl>;
using SymbolicData = pinocchio::DataTpl<SX, 0, ArmJointCollectionTpl>;
using SymbolicVector = Eigen::Matrix<SX, Eigen::Dynamic, 1>;
using SymbolicMatrix = Eigen::Matrix<SX, Eigen::Dynamic, Eigen::Dynamic>;

inline SymbolicVector entries(const SX& symbol) {
  SymbolicVector out(symbol.size1());
  for (casadi_int i = 0; i < symbol.size1(); ++i) out[i] = symbol(i);
  return out;
}

// A dense CasADi matrix of the entries (the kernel reads every output as dense, column-major).
template <class Derived>
SX expression(const Eigen::MatrixBase<Derived>& value) {
  SX out = SX::zeros(value.rows(), value.cols());
  for (Eigen::Index i = 0; i < value.rows(); ++i)
    for (Eigen::Index j = 0; j < value.cols(); ++j) out(i, j) = value(i, j);
  return out;
}

// crba and computeMinverse fill the upper triangle only.
inline SymbolicMatrix symmetric(SymbolicMatrix upper) {
  upper.triangularView<Eigen::StrictlyLower>() = upper.transpose().triangularView<Eigen::StrictlyLower>();
  return upper;
}

// The inputs: q, v (or w), a (or tau), h, and pi, 10 per body; the model with them.
struct Symbols {
  SX q, v, a, h, pi;
  SymbolicModel with_gravity, without_gravity;
  SymbolicVector qs, vs, as, hs, zero;
  explicit Symbols(const ArmModel& model);
};

// forward, computed_torque, mass, gravity (functions_motion.cpp).
void add_motion_functions(const Symbols& s, std::vector<casadi::Function>& out);
// coriolis, minverse, regressor (functions_terms.cpp).
void add_term_functions(const Symbols& s, std::vector<casadi::Function>& out);

}  // namespace nnsmc::codegen
