// The true plant, eq. (1): the robot carrying the current payload, joint friction, forward dynamics
// by aba. Twin of simulation/plant.py.
#pragma once

#include <vector>

#include <pinocchio/algorithm/aba.hpp>

#include "actuators.hpp"
#include "integrators.hpp"
#include "model.hpp"

namespace nnsmc {

struct PlantSpec {
  ModelHandle robot;                 // the payload-free robot
  int payload_joint = 0;             // PayloadAttachment.joint
  Eigen::Vector3d lever = Eigen::Vector3d::Zero();           // PayloadAttachment.lever [m]
  Eigen::Matrix3d inertia_per_kg = Eigen::Matrix3d::Zero();  // PayloadAttachment.inertia_per_kg
  std::vector<long> change_steps;    // PayloadSchedule.changes, the one rule, computed in Python:
  std::vector<double> change_masses; // period change_steps[i] on carries change_masses[i] [kg]
  Vector viscous, coulomb;           // f1 [N m s/rad], f2 [N m]
  ActuatorSpec actuators;
};

class Plant {
 public:
  explicit Plant(const PlantSpec& spec)
      : spec_(spec), model_(spec.robot->model), data_(model_), body_(model_.inertias[spec.payload_joint]),
        tau_(spec.viscous.size()) {
    has_friction_ = (spec.viscous.array() != 0.0).any() || (spec.coulomb.array() != 0.0).any();
    load_payload(spec.change_masses.empty() ? 0.0 : spec.change_masses[0]);
  }

  // Plant.load_payload and PayloadAttachment.loaded: the carrying body plus the payload's inertia.
  void load_payload(double mass) {
    mass_ = mass;
    model_.inertias[spec_.payload_joint] =
        mass == 0.0 ? body_ : body_ + Inertia(mass, spec_.lever, Eigen::Matrix3d(mass * spec_.inertia_per_kg));
  }

  // The payload changes due at control period k, from the change after `next` on; returns the
  // index of the next change still ahead.
  size_t load_payload_at_step(long k, size_t next) {
    while (next < spec_.change_steps.size() && k >= spec_.change_steps[next]) load_payload(spec_.change_masses[next++]);
    return next;
  }

  double mass() const { return mass_; }

  // qddot = M^-1 (tau - tau_f - C v - G) with the loaded payload [rad/s^2]; with `held` the
  // Coulomb term uses that sign instead of sign(v) (a Jacobian, rosenbrock.hpp).
  void accel(const Vector& q, const Vector& v, const Vector& tau, Vector& out, const Vector* held = nullptr) {
    if (has_friction_) {
      for (Eigen::Index i = 0; i < tau.size(); ++i)  // JointFriction.torque
        tau_[i] = tau[i] - (spec_.viscous[i] * v[i] + spec_.coulomb[i] * (held ? (*held)[i] : sign(v[i])));
      out = pinocchio::aba(model_, data_, q, v, tau_);
    } else {
      out = pinocchio::aba(model_, data_, q, v, tau);
    }
  }

 private:
  const PlantSpec& spec_;
  Model model_;  // this run's copy: its payload body changes during the run
  Data data_;
  Inertia body_;
  Vector tau_;
  double mass_ = 0.0;
  bool has_friction_ = false;
};

// Plant.start, hold and advance of plant.py for torque sources: the actuator limits, the torque
// held over the control period, `substeps` RK4 steps. The sampled loop's other drive is the
// HydraulicPlant of hydraulics/plant.hpp.
class TorqueSources {
 public:
  TorqueSources(Plant& plant, const ActuatorSpec& actuators, int n)
      : plant_(plant), actuators_(actuators), tau_(Vector::Zero(n)), rk4_(n) {}

  void start() { tau_.setZero(); }

  const Vector& hold(const Vector& tau_cmd, double dt) {
    if (actuators_.limited) apply_limits(actuators_, tau_cmd, dt, tau_); else tau_ = tau_cmd;
    return tau_;
  }

  template <class Log>
  void record(Log&, long) const {}  // no extra signals

  void advance(double t, Vector& q, Vector& v, double dt, int substeps) {
    const double h = dt / substeps;
    auto held = [&](double, const Vector& q_stage, const Vector& v_stage, Vector& a) {
      plant_.accel(q_stage, v_stage, tau_, a);
    };
    for (int i = 0; i < substeps; ++i) rk4_.step(held, t + i * h, q, v, h, nullptr);
  }

 private:
  Plant& plant_;
  const ActuatorSpec& actuators_;
  Vector tau_;
  RK4 rk4_;
};

}  // namespace nnsmc
