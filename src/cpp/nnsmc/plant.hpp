// The true plant, eq. (1): the robot carrying the current payload, joint friction, forward dynamics
// by aba. Twin of plant/plant.py.
#pragma once

#include <vector>

#include "actuators.hpp"
#include "integrators.hpp"
#include "model.hpp"
#include "model/dynamics.hpp"

namespace nnsmc {

// Where the payload sits, per kg, in the joint that carries it (model/robot.py).
struct PayloadAttachment {
  int joint = 0;
  Eigen::Vector3d lever = Eigen::Vector3d::Zero();           // centre of mass in the joint frame [m]
  Eigen::Matrix3d inertia_per_kg = Eigen::Matrix3d::Zero();  // [m^2]
};
NNSMC_FIELDS(PayloadAttachment, joint, lever, inertia_per_kg)

// PayloadSchedule.changes, the one rule, computed in Python: from control period steps[i] on the
// plant carries masses[i] [kg].
struct PayloadChanges {
  std::vector<long> steps;
  std::vector<double> masses;
};
NNSMC_FIELDS(PayloadChanges, steps, masses)

// tau_f = f1 qdot + f2 sign(qdot) (plant/plant.py).
struct JointFriction {
  Vector viscous, coulomb;  // f1 [N m s/rad], f2 [N m]
};
NNSMC_FIELDS(JointFriction, viscous, coulomb)

struct PlantSpec {
  ModelHandle robot;  // the payload-free robot
  PayloadAttachment attachment;
  PayloadChanges changes;
  JointFriction friction;
  ActuatorSpec actuators;
};
NNSMC_FIELDS(PlantSpec, robot, attachment, changes, friction, actuators)

class Plant {
 public:
  explicit Plant(const PlantSpec& spec)
      : spec_(spec), model_(spec.robot->model), data_(model_), body_(model_.inertias[spec.attachment.joint]),
        tau_(spec.friction.viscous.size()) {
    has_friction_ = (spec.friction.viscous.array() != 0.0).any() || (spec.friction.coulomb.array() != 0.0).any();
    load_payload(spec.changes.masses.empty() ? 0.0 : spec.changes.masses[0]);
  }

  // Plant.load_payload and PayloadAttachment.loaded: the carrying body plus the payload's inertia.
  void load_payload(double mass) {
    mass_ = mass;
    const PayloadAttachment& at = spec_.attachment;
    model_.inertias[at.joint] = mass == 0.0 ? body_ : body_ + Inertia(mass, at.lever, Eigen::Matrix3d(mass * at.inertia_per_kg));
  }

  // The payload changes due at control period k, from the change after `next` on; returns the
  // index of the next change still ahead.
  size_t load_payload_at_step(long k, size_t next) {
    const PayloadChanges& changes = spec_.changes;
    while (next < changes.steps.size() && k >= changes.steps[next]) load_payload(changes.masses[next++]);
    return next;
  }

  double mass() const { return mass_; }

  // qddot = M^-1 (tau - tau_f - C v - G) with the loaded payload [rad/s^2]; with `held` the
  // Coulomb term uses that sign instead of sign(v) (a Jacobian, rosenbrock.hpp).
  void accel(const Vector& q, const Vector& v, const Vector& tau, Vector& out, const Vector* held = nullptr) {
    if (has_friction_) {
      for (Eigen::Index i = 0; i < tau.size(); ++i)  // JointFriction.torque
        tau_[i] = tau[i] - (spec_.friction.viscous[i] * v[i] + spec_.friction.coulomb[i] * (held ? (*held)[i] : sign(v[i])));
      out = dynamics::aba(model_, data_, q, v, tau_);
    } else {
      out = dynamics::aba(model_, data_, q, v, tau);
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
