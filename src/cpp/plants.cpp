// The plants' translation unit: the rigid plant's dynamics (aba through the library, friction,
// payload), the torque sources and the hydraulic plant (plant/plant.hpp,
// plant/hydraulics/plant.hpp declare them).
#include <algorithm>
#include <cmath>

#include "nnsmc/model/dynamics.hpp"
#include "nnsmc/plant/actuators.hpp"
#include "nnsmc/plant/hydraulics/chamber.hpp"
#include "nnsmc/plant/hydraulics/cylinder_actuator.hpp"
#include "nnsmc/plant/hydraulics/end_stop.hpp"
#include "nnsmc/plant/hydraulics/inner_loop.hpp"
#include "nnsmc/plant/hydraulics/plant.hpp"
#include "nnsmc/plant/hydraulics/seal_friction.hpp"
#include "nnsmc/plant/hydraulics/servo_valve.hpp"
#include "nnsmc/plant/plant.hpp"

namespace nnsmc {

Plant::Plant(const PlantSpec& spec)
    : spec_(spec), model_(spec.robot->model), dynamics_(*spec.robot, &model_), body_(model_.inertias[spec.attachment.joint]),
      tau_(spec.friction.viscous.size()) {
  has_friction_ = (spec.friction.viscous.array() != 0.0).any() || (spec.friction.coulomb.array() != 0.0).any();
  load_payload(spec.changes.masses.empty() ? 0.0 : spec.changes.masses[0]);
}

void Plant::load_payload(double mass) {
  mass_ = mass;
  const PayloadAttachment& at = spec_.attachment;
  model_.inertias[at.joint] = mass == 0.0 ? body_ : body_ + Inertia(mass, at.lever, Eigen::Matrix3d(mass * at.inertia_per_kg));
  dynamics_.body_changed(at.joint);
}

size_t Plant::load_payload_at_step(long k, size_t next) {
  const PayloadChanges& changes = spec_.changes;
  while (next < changes.steps.size() && k >= changes.steps[next]) load_payload(changes.masses[next++]);
  return next;
}

void Plant::accel(const Vector& q, const Vector& v, const Vector& tau, Vector& out, const Vector* held) {
  if (has_friction_) {
    for (Eigen::Index i = 0; i < tau.size(); ++i)  // JointFriction.torque
      tau_[i] = tau[i] - (spec_.friction.viscous[i] * v[i] + spec_.friction.coulomb[i] * (held ? (*held)[i] : sign(v[i])));
    out = dynamics_.forward(q, v, tau_);
  } else {
    out = dynamics_.forward(q, v, tau);
  }
}

TorqueSources::TorqueSources(Plant& plant, const ActuatorSpec& actuators, int n)
    : plant_(plant), actuators_(actuators), tau_(Vector::Zero(n)), rk4_(n) {}

const Vector& TorqueSources::hold(const Vector& tau_cmd, double dt) {
  if (actuators_.limited) apply_limits(actuators_, tau_cmd, dt, tau_); else tau_ = tau_cmd;
  return tau_;
}

void TorqueSources::advance(double t, Vector& q, Vector& v, double dt, int substeps) {
  const double h = dt / substeps;
  auto held = [&](double, const Vector& q_stage, const Vector& v_stage, Vector& a) {
    plant_.accel(q_stage, v_stage, tau_, a);
  };
  for (int i = 0; i < substeps; ++i) rk4_.step(held, t + i * h, q, v, h, nullptr);
}

HydraulicPlant::HydraulicPlant(const HydraulicSpec& spec, Plant& arm, int n)
    : spec_(spec), arm_(arm), n_(n), x_(6 * n), tau_ref_(n), q_(n), v_(n), a_(n), y_(n), jacobian_(n), stop_(n),
      torque_(n), command_(n), rate_a_(n), rate_b_(n), k1_(6 * n),
      k2_(6 * n), k3_(6 * n), k4_(6 * n), stage_(6 * n), memory_(Vector::Zero(n)) {}

const Vector& HydraulicPlant::hold(const Vector& tau_cmd, double) {
  tau_ref_ = tau_cmd;
  terms(x_, tau_ref_);
  for (int i = 0; i < n_; ++i) memory_[i] = valve_played(spec_.valve, command_[i], memory_[i]);
  return torque_;
}

void HydraulicPlant::record(HydraulicLog& log, long row) const {
  log.p_a.row(row) = x_.segment(2 * n_, n_).transpose();
  log.p_b.row(row) = x_.segment(3 * n_, n_).transpose();
  log.spool.row(row) = x_.segment(4 * n_, n_).transpose();
  log.valve_command.row(row) = command_.transpose();
  log.stop_torque.row(row) = (jacobian_.array() * stop_.array()).transpose();
  for (int i = 0; i < n_; ++i) log.valve_saturated(row, i) = std::abs(command_[i]) >= 1.0 ? 1.0 : 0.0;
}

void HydraulicPlant::advance(double, Vector& q, Vector& v, double dt, int substeps) {
  x_.head(n_) = q;
  x_.segment(n_, n_) = v;
  const double h = dt / substeps;
  for (int s = 0; s < substeps; ++s) {
    rhs(x_, k1_);
    stage_ = x_ + (0.5 * h) * k1_;
    rhs(stage_, k2_);
    stage_ = x_ + (0.5 * h) * k2_;
    rhs(stage_, k3_);
    stage_ = x_ + h * k3_;
    rhs(stage_, k4_);
    x_ = x_ + (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
    const double low = spec_.fluid.tank_pressure, high = spec_.fluid.supply_pressure;
    for (int i = 2 * n_; i < 4 * n_; ++i) x_[i] = std::min(std::max(x_[i], low), high);
  }
  q = x_.head(n_);
  v = x_.segment(n_, n_);
}

void HydraulicPlant::terms(const Vector& x, const Vector& tau_ref) {
  const ActuatorArrays& s = spec_.arrays;
  const double ps = spec_.fluid.supply_pressure, pt = spec_.fluid.tank_pressure, beta = spec_.fluid.bulk_modulus;
  for (int i = 0; i < n_; ++i) {
    y_[i] = x[i];
    jacobian_[i] = 1.0;
  }
  for (int joint : s.cylinders) cylinder_kinematics(spec_.cylinder, x[joint], y_[joint], jacobian_[joint]);
  for (int i = 0; i < n_; ++i) {
    const double p_a = x[2 * n_ + i], p_b = x[3 * n_ + i], a_a = s.area_a[i], a_b = s.area_b[i];
    const double dead = s.dead_volume[i];
    ActuatorPoint point{a_a, a_b, s.leakage[i], jacobian_[i], jacobian_[i] * x[n_ + i], p_a, p_b, 0.0, 0.0};
    // floor at half the dead volume: only a run deep inside a stop gets there
    point.volume_a = std::max(dead + a_a * (y_[i] - s.travel_low[i]), 0.5 * dead);
    point.volume_b = std::max(dead + a_b * (s.travel_high[i] - y_[i]), 0.5 * dead);
    stop_[i] = end_stop_force(y_[i], point.ydot, s.stop_low[i], s.stop_high[i], s.stop_stiffness[i],
                              s.stop_damping[i]);
    const double seal = seal_friction_force(spec_.seal_friction, i, point.ydot, p_a, p_b);
    torque_[i] = jacobian_[i] * (a_a * p_a - a_b * p_b - seal + stop_[i]);  // eq. (5)
    command_[i] = inner_loop_command(spec_.inner_loop, spec_.fluid, spec_.valve, point, tau_ref[i]);
    double flow_a, flow_b;
    valve_flows(spec_.valve, x[4 * n_ + i], p_a, p_b, ps, pt, flow_a, flow_b);
    const double leakage = s.leakage[i] * (p_a - p_b);
    const double rate_a = pressure_rate(beta, point.volume_a, flow_a, a_a * point.ydot, leakage);
    const double rate_b = pressure_rate(beta, point.volume_b, flow_b, -a_b * point.ydot, -leakage);
    rate_a_[i] = clamped_rate(p_a, rate_a, pt, ps);
    rate_b_[i] = clamped_rate(p_b, rate_b, pt, ps);
  }
}

void HydraulicPlant::rhs(const Vector& x, Vector& xdot) {
  terms(x, tau_ref_);
  q_ = x.head(n_);
  v_ = x.segment(n_, n_);
  arm_.accel(q_, v_, torque_, a_);
  xdot.head(n_) = v_;
  xdot.segment(n_, n_) = a_;
  xdot.segment(2 * n_, n_) = rate_a_;
  xdot.segment(3 * n_, n_) = rate_b_;
  xdot.segment(4 * n_, n_) = x.segment(5 * n_, n_);
  for (int i = 0; i < n_; ++i)
    xdot[5 * n_ + i] = spool_acceleration(spec_.valve, valve_played(spec_.valve, command_[i], memory_[i]),
                                          x[4 * n_ + i], x[5 * n_ + i]);
}

}  // namespace nnsmc
