// The true plant, eq. (1): one model per payload level, joint friction, forward dynamics by aba.
// Twin of simulation/plant.py.
#pragma once

#include <vector>

#include <pinocchio/algorithm/aba.hpp>

#include "model.hpp"

namespace nnsmc {

struct PlantSpec {
  std::vector<ModelHandle> levels;  // levels[i] carries payload mass i of the schedule
  std::vector<long> switch_steps;   // first control period of each level after the first
                                    // (Plant.level_steps, the one rule, computed in Python)
  Vector viscous, coulomb;          // f1 [N m s/rad], f2 [N m]
};

inline double sign(double x) { return (x > 0.0) - (x < 0.0); }  // numpy.sign, sign(0) = 0

class Plant {
 public:
  explicit Plant(const PlantSpec& spec) : spec_(spec), tau_(spec.viscous.size()) {
    for (const auto& level : spec.levels) datas_.emplace_back(level->model);
    has_friction_ = (spec.viscous.array() != 0.0).any() || (spec.coulomb.array() != 0.0).any();
  }

  // qddot = M^-1 (tau - tau_f - C v - G) on the model of payload level `level` [rad/s^2]; with
  // `held` the Coulomb term uses that sign instead of sign(v) (a Jacobian, rosenbrock.hpp).
  void accel(int level, const Vector& q, const Vector& v, const Vector& tau, Vector& out,
             const Vector* held = nullptr) {
    const Model& model = spec_.levels[level]->model;
    Data& data = datas_[level];
    if (has_friction_) {
      for (Eigen::Index i = 0; i < tau.size(); ++i)  // JointFriction.torque
        tau_[i] = tau[i] - (spec_.viscous[i] * v[i] + spec_.coulomb[i] * (held ? (*held)[i] : sign(v[i])));
      out = pinocchio::aba(model, data, q, v, tau_);
    } else {
      out = pinocchio::aba(model, data, q, v, tau);
    }
  }

  // The payload level active in control period k: a switch applies from the first control
  // instant at or after its time (the one rule; Python computes switch_steps from the times).
  int level_at_step(long k, int level) const {
    while (level + 1 < static_cast<int>(spec_.levels.size()) && k >= spec_.switch_steps[level])
      ++level;
    return level;
  }

 private:
  const PlantSpec& spec_;
  std::vector<Data> datas_;
  Vector tau_;
  bool has_friction_ = false;
};

}  // namespace nnsmc
